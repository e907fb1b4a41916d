"""The glTF loader's limits: what a scene file may hold (checked while it is read)."""

#: Largest scene accepted: the file itself plus every external buffer and image it names.
MAX_SCENE_BYTES = 256 * 1024 * 1024
#: Largest texture accepted, in pixels (width * height): 64 MiB decoded as RGBA8.
MAX_TEXTURE_PIXELS = 4096 * 4096
#: Largest sum of decoded texture pixels (day and night, derived ones included): 256 MiB.
MAX_TOTAL_TEXTURE_PIXELS = 64 * 1024 * 1024
#: Most nodes a file may hold, and most MSFT_lod levels one node may list.
MAX_NODES = 100_000
MAX_LOD_LEVELS = 8
#: Most animated nodes above a node (each one is evaluated every frame for each mover).
MAX_ANIMATED_DEPTH = 32
#: Most materials: the size of u_material[] in shaders/scene.glsl (render.meshdata.MAX_MATERIALS).
MAX_MATERIALS = 32
#: Largest vertex coordinate accepted, metres from the scene origin (about the Earth's size).
MAX_COORDINATE_M = 1.0e7
