# expect: control character U+0007
# with: control-character.yaml
# file: control-character.yaml
# line: 5
name: extends-control-character
extends: control-character
