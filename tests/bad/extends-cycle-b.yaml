# expect: 'extends' makes a cycle: extends-cycle-b → extends-cycle-a → extends-cycle-b
# with: extends-cycle-a.yaml
# file: extends-cycle-a.yaml
# line: 6
name: extends-cycle-b
extends: extends-cycle-a
title: Other half of an extends cycle
