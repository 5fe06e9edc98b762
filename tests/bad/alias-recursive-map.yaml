# expect: the alias *l lies inside the value it names (a recursive alias)
# line: 5
name: alias-recursive-map
title: t
derivation: &l {a: *l}
