# The hall (hall.yaml: 12 x 12 x 3.5 m, the standard landpad on a 0.14 m box at the origin) with
# pad-like distractors 1.4-3.3 m from the pad: a plain ring, a disc, rings with other letters (X,
# A, T, N, E, Y, +), a double ring and an elliptical ring, on the floor and on three more boxes.
# Far starts among them: `alight eval land --envelope far --scene hall_cluttered`.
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
  - name: low_box
    size: [0.55, 0.55, 0.14]
    position: [-2.2, 1.6]
    texture: {texture: noise, seed: 52, color: [120, 140, 110], color2: [70, 85, 60], texel: 0.003, size: 256}
    top: {texture: solid, seed: 53, color: [125, 130, 120], texel: 0.003, size: 256}
  - name: step
    size: [0.5, 0.5, 0.3]
    position: [2.4, -2.1]
    yaw: -15
    texture: {texture: tiles, seed: 55, color: [170, 170, 175], color2: [90, 90, 95], texel: 0.003, size: 256}
  - name: step2
    size: [0.5, 0.5, 0.14]
    position: [-1.5, -2.6]
    texture: {texture: tiles, seed: 56, color: [170, 170, 175], color2: [90, 90, 95], texel: 0.003, size: 256}
    top: {texture: solid, seed: 57, color: [130, 125, 120], texel: 0.003, size: 256}

markers:
  - {type: ring, radius: 0.135, on: floor, position: [1.4, -0.6]}
  - {type: disc, radius: 0.10, on: floor, position: [-1.2, -1.3]}
  - {type: ring_letter, letter: X, radius: 0.135, on: low_box, position: [-2.2, 1.6], yaw: 20}
  - {type: ring_letter, letter: A, radius: 0.135, on: floor, position: [1.3, 0.4], yaw: -30}
  - {type: ring_letter, letter: T, radius: 0.12, on: step, position: [2.4, -2.1]}
  - {type: ring_letter, letter: N, radius: 0.135, on: step2, position: [-1.5, -2.6], yaw: 70}
  - {type: ring_letter, letter: E, radius: 0.135, on: floor, position: [-2.8, 0.2], yaw: 10}
  - {type: ring_letter, letter: Y, radius: 0.135, on: floor, position: [0.4, 2.6], yaw: -50}
  - {type: double_ring, radius: 0.14, on: floor, position: [-1.3, 0.9]}
  - {type: ellipse, radius: 0.16, aspect: 0.55, on: floor, position: [0.5, -1.9], yaw: 40}
  - {type: ring_letter, letter: "+", radius: 0.135, on: floor, position: [2.9, 1.5], yaw: 5}

pad:
  on: pad_box
  radius: 0.135                  # r, the ring's outer radius, metres
  yaw: 0.0                       # degrees about world z

lighting:
  ambient: 0.55
  direction: [0.35, 0.55, 1.0]   # toward the light
