# Defaults every knot in this folder inherits. A knot file overrides any key here;
# nested mappings merge key by key. All lengths in mm (the key says so).
material:
  string_diameter_mm: 3.5      # the thesis' nylon/yarn cords were 3–4 mm
fixture:
  arrangement: auto            # four-piece | six-piece | spool | auto (DESIGN §2)
  tightening: sliders          # none | sliders | tilted
  tight: traced                # traced (the photo's geometry) | reduce (ReduceRopeLength, §4.3.3)
  channel_mm: 7.5              # square channel side; §4.1 found 7–8 mm best
  rod_diameter_mm: 6.0         # bought steel rod (hardware parameter, not scaled)
printer:
  bed_mm: [250, 210, 210]      # x, y, z build volume
