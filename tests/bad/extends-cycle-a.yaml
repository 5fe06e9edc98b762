# expect: 'extends' makes a cycle: extends-cycle-a → extends-cycle-b → extends-cycle-a
# with: extends-cycle-b.yaml
# file: extends-cycle-b.yaml
# line: 6
name: extends-cycle-a
extends: extends-cycle-b
title: Half of an extends cycle
