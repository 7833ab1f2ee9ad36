# A hall for starts far from the pad (`alight eval land --envelope far`, 3-5 m): 12 x 12 x 3.5 m with
# textured floor and walls (rich enough for FAST / ORB tracking) and the standard landpad on a
# 0.14 m box at the world origin, so the pad's centre is at (0, 0, 0.14).
# World frame: z up, floor at z = 0, metres; colours [r, g, b]. See include/alight/render/scene.h.
room:
  size: [12.0, 12.0, 3.5]        # x, y, z extents, metres
  center: [0.0, 0.0]             # horizontal centre
  floor: {texture: planks, seed: 12, color: [168, 124, 82], color2: [96, 66, 40], texel: 0.008, size: 1024}
  walls: {texture: posters, seed: 22, color: [206, 200, 188], color2: [150, 144, 136], texel: 0.008, size: 512}
  ceiling: {texture: tiles, seed: 31, color: [228, 228, 222], color2: [170, 170, 165], texel: 0.01, size: 256}

boxes:
  - name: pad_box                # the box the pad lies on (the paper's 0.14 m box)
    size: [0.50, 0.50, 0.14]
    position: [0.0, 0.0]         # centre of the bottom face, on the floor
    texture: {texture: noise, seed: 41, color: [150, 110, 70], color2: [95, 70, 45], texel: 0.003, size: 256}
    top: {texture: solid, seed: 42, color: [130, 125, 120], texel: 0.003, size: 256}

pad:
  on: pad_box
  radius: 0.135                  # r, the ring's outer radius, metres
  yaw: 0.0                       # degrees about world z

lighting:
  ambient: 0.55
  direction: [0.35, 0.55, 1.0]   # toward the light
