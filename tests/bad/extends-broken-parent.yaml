# expect: fixture.channel_mm
# expect: 99 in mm is outside the sensible range [2.0, 30.0]
# with: channel-too-wide.yaml
# file: channel-too-wide.yaml
# line: 14
name: extends-broken-parent
extends: channel-too-wide
material: {string_diameter_mm: 3}
fixture: {tightening: none}
