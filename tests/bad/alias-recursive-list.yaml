# expect: the alias *l lies inside the value it names (a recursive alias)
# line: 4
name: alias-recursive-list
title: &l [*l]
derivation: d
