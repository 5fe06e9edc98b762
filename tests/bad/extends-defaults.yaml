# expect: extends: 'extends: defaults' names the defaults file
# line: 4
name: extends-defaults
extends: defaults
