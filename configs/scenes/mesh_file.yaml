# A scene loaded from a mesh file: a 4 x 3 x 2.5 m room with a table and a
# ceiling lamp panel (assets/room.obj + room.mtl + two 64 x 64 PNG textures).
# Objects named floor/wall_*/ceiling/table get those semantic classes.
scene:
  type: file
  file: assets/room.obj      # relative to this file; any format assimp reads
  up_axis: auto              # auto: OBJ is y-up by convention; or y / z
  unit_scale: 0              # metres per file unit; 0 = the file's metadata (OBJ has none: 1)
  scale: 1.0                 # extra uniform scale
  offset: [-2.0, -1.5, 0.0]  # metres, applied last: the floor's centre at the origin
  lights:                    # replace the default sun and ceiling lamp
    - type: area             # the lamp panel in the mesh
      position: [0.0, 0.0, 2.48]
      direction: [0, 0, -1]  # emits downwards
      size: [0.6, 0.6]       # metres
      color: [1.0, 0.95, 0.85]
      intensity: 6.0
    - type: point            # fill light in a corner
      position: [1.4, 1.0, 2.1]
      intensity: 3.0
  ambient: 0.1
