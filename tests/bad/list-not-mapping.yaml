# expect: a knot file is a mapping of keys
# line: 3
- name: list-not-mapping
- title: A list, not a mapping
