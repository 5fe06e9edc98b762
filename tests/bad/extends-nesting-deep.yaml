# expect: the YAML nests more than 32 levels deep
# with: nesting-deep.yaml
# file: nesting-deep.yaml
# line: 5
name: extends-nesting-deep
extends: nesting-deep
