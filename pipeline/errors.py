"""The one exception type a user can cause, and how it is shown.

Every error a user can trigger (bad YAML, a drawing that does not match its Gauss
code, a constraint that cannot be met) is raised as :class:`KnotError`. The CLI
prints it as ``error: <file>:<line>: <where>: <what>`` plus a ``fix:`` line and
exits with status 2, without a traceback and without touching ``build/<name>/``.
"""

from __future__ import annotations

EXIT_USER_ERROR = 2


class KnotError(Exception):
    """A problem in the user's input, with where it is and how to fix it.

    Parameters
    ----------
    what : str
        What is wrong, in one sentence.
    file : str, optional
        The file the problem is in (as the user typed it, e.g. ``knots/foo.yaml``).
    line : int, optional
        1-based line in ``file``.
    where : str, optional
        The key path (``strands[0].points[4]``) or a position (``at (120.0, 88.5) px``).
    fix : str, optional
        What the user can do about it.
    """

    def __init__(self, what, *, file=None, line=None, where=None, fix=None):
        super().__init__(what)
        self.what = what
        self.file = file
        self.line = line
        self.where = where
        self.fix = fix

    def located(self, file=None, line=None):
        """Return self with the file/line filled in where they were unknown."""
        if self.file is None:
            self.file = file
        if self.line is None:
            self.line = line
        return self

    def render(self) -> str:
        """The message as the CLI prints it."""
        loc = ""
        if self.file:
            loc = self.file + (f":{self.line}" if self.line else "") + ": "
        where = f"{self.where}: " if self.where else ""
        text = f"error: {loc}{where}{self.what}"
        if self.fix:
            text += f"\n  fix: {self.fix}"
        return text

    def __reduce__(self):  # picklable across process pools with its fields
        return (_rebuild, (self.what, self.file, self.line, self.where, self.fix))


def _rebuild(what, file, line, where, fix):
    return KnotError(what, file=file, line=line, where=where, fix=fix)
