# Hand-labelled ellipses in the sample pictures of Debian's python3-skimage package (its
# skimage/data folder; `make eval-photos` unpacks the package without installing it). Read by
# `alight eval ellipses --truth data/photos/skimage_samples.yaml`. A second, held-out set: labelled
# in session 11 before the detector's photograph checks were built; their thresholds were chosen on
# opencv_samples.yaml. Not perfectly blind: one histogram looked at during that work held both
# sets. Do not tune on these pictures.
#
# Protocol as in opencv_samples.yaml: both detectors' ellipses merged and drawn numbered
# (`--draft`), each judged by eye; truth is the outline of a round object or print, ignored are
# highlights, outlines cut by the border and structures whose outline cannot be told; every other
# detection is false. Left out as too ambiguous to judge: hubble_deep_field (galaxies), ihc (stained
# tissue), gravel (rounded pebbles).
# Ellipses: [cx, cy, a, b, theta_deg], image pixels (origin at the top-left pixel's centre,
# a >= b semi-axes, theta from x toward y).
source_dir: ../../build/photos/skimage/usr/lib/python3/dist-packages/skimage/data  # relative to this file
min_iou: 0.8
images:
  - file: coins.png
    note: "24 coins on a dark background, all labelled. The inner rim of one coin and a relief inside another are ignored."
    ellipses:
      - [334.8, 43.6, 29.2, 28.4, -1.7]  # ours+ED
      - [46.0, 259.8, 28.2, 27.7, -11.3]  # ours+ED
      - [172.5, 261.2, 28.2, 26.4, 1.4]  # ours+ED
      - [300.6, 263.2, 26.0, 24.6, -17.7]  # ours+ED
      - [270.6, 118.8, 25.3, 24.4, 0.8]  # ours+ED
      - [212.5, 193.1, 23.8, 23.4, -1.0]  # ours+ED
      - [215.3, 51.2, 23.2, 22.3, 2.1]  # ours+ED
      - [244.0, 263.4, 24.1, 23.4, -11.8]  # ours+ED
      - [155.3, 50.8, 23.3, 22.7, 6.1]  # ours+ED
      - [358.2, 267.8, 22.3, 21.2, -0.4]  # ours+ED
      - [101.7, 195.5, 21.9, 21.5, -1.6]  # ours+ED
      - [113.8, 265.6, 21.4, 21.1, 1.9]  # ours+ED
      - [44.1, 54.4, 21.6, 20.1, -6.0]  # ours+ED
      - [44.6, 124.3, 20.7, 20.1, -17.1]  # ours+ED
      - [276.1, 52.5, 20.2, 19.4, 6.8]  # ours+ED
      - [205.3, 123.9, 20.1, 19.3, -13.3]  # ours+ED
      - [336.2, 124.3, 19.5, 19.3, -20.1]  # ours+ED
      - [154.2, 197.8, 19.3, 19.1, -1.4]  # ours+ED
      - [100.5, 56.0, 19.7, 17.4, 10.2]  # ours+ED
      - [43.7, 197.5, 19.1, 18.7, 26.1]  # ours+ED
      - [153.6, 127.2, 19.2, 18.0, -2.9]  # ours+ED
      - [347.1, 186.6, 31.9, 31.3, 1.5]  # ours+ED
      - [273.5, 194.3, 22.7, 22.1, 24.6]  # ours+ED
      - [102.4, 125.8, 19.0, 18.8, -29.2]  # ours+ED
    ignore:
      - [346.1, 184.5, 24.7, 24.1, 51.3]  # ours
      - [97.3, 54.6, 10.0, 7.9, -24.1]  # ours
  - file: coffee.png
    note: "A cup on a saucer from above: the cup's outer and inner rim and the coffee's surface are labelled; the spoon's bowl (egg-shaped) is ignored. Neither detector finds the saucer."
    ellipses:
      - [290.4, 112.7, 117.8, 94.8, 6.7]  # ours+ED
      - [291.0, 112.7, 98.3, 80.5, 7.4]  # ours+ED
      - [285.7, 146.6, 81.5, 51.8, 3.8]  # ED
    ignore:
      - [365.4, 285.1, 42.1, 36.9, -52.8]  # ours+ED
  - file: motorcycle_left.png
    note: "A motorcycle from the side: the two rims and the rear tyre's outline are labelled. The engine cover, the headlight, the tank badge, a lamp, the hubs, the rims' second edges and a wheel cut by the left border are ignored. Neither detector finds the front tyre."
    ellipses:
      - [589.9, 366.7, 80.1, 46.1, 49.1]  # ours+ED
      - [199.2, 318.6, 51.4, 47.7, 47.9]  # ours+ED
      - [202.8, 313.1, 82.3, 82.3, 0.0]  # ED
    ignore:
      - [368.5, 336.6, 18.5, 17.0, 23.0]  # ours
      - [369.6, 336.1, 15.7, 13.0, 41.4]  # ours
      - [13.2, 197.8, 25.5, 24.0, -39.8]  # ours+ED
      - [539.1, 156.6, 28.4, 15.1, -66.9]  # ours
      - [534.2, 153.8, 28.4, 25.6, -82.8]  # ED
      - [440.2, 186.9, 20.0, 15.6, -34.2]  # ours
      - [443.0, 190.8, 20.8, 20.8, 0.0]  # ED
      - [288.3, 187.3, 6.4, 4.4, 84.1]  # ours
      - [200.8, 321.0, 59.1, 53.6, 42.1]  # ED
      - [581.5, 372.2, 26.3, 14.7, 49.3]  # ED
      - [571.6, 130.1, 12.7, 12.7, 0.0]  # ED
  - file: astronaut.png
    note: "A portrait: the mission patch's two circles and the neck ring's two edges are labelled. The helmet's highlights and the cut glove ring are ignored."
    ellipses:
      - [170.3, 386.7, 38.1, 37.7, -14.3]  # ours+ED
      - [208.1, 214.1, 84.4, 43.4, 26.9]  # ours+ED
      - [211.1, 210.9, 91.6, 51.7, 28.0]  # ED
      - [167.8, 389.6, 46.2, 46.2, 0.0]  # ED
    ignore:
      - [383.6, 367.8, 19.8, 10.7, -11.0]  # ours
      - [166.0, 491.7, 27.4, 27.4, 0.0]  # ED
      - [429.6, 442.2, 27.9, 19.0, -65.2]  # ED
      - [167.1, 490.6, 13.9, 13.9, 0.0]  # ED
  - file: camera.png
    note: "A cameraman: no ellipse. The ear is ignored."
    ellipses: []
    ignore:
      - [188.9, 139.9, 14.3, 9.8, 75.2]  # ours+ED
  - file: chelsea.png
    note: "A cat's face: the two irises are labelled, the slit pupils ignored."
    ellipses:
      - [170.2, 114.0, 31.3, 27.0, 20.3]  # ours+ED
      - [314.4, 133.2, 27.7, 23.3, -56.5]  # ours
    ignore:
      - [173.4, 110.7, 17.4, 9.7, -77.5]  # ours
      - [314.5, 130.5, 14.7, 8.0, -81.7]  # ours
  - file: rocket.jpg
    note: "A rocket on its pad at night: no ellipse."
    ellipses: []
  - file: moon.png
    note: "Lunar surface: the one clear crater rim is labelled, a dark irregular spot ignored."
    ellipses:
      - [120.4, 87.5, 24.7, 24.7, 0.0]  # ED
    ignore:
      - [345.8, 113.7, 19.3, 14.5, 29.7]  # ours
  - file: retina.jpg
    note: "A fundus photograph: the round field of view is labelled. Neither detector finds the optic disc."
    ellipses:
      - [704.0, 702.8, 695.9, 694.5, -83.8]  # ours
  - file: cell.png
    note: "One round cell on a grainy background."
    ellipses:
      - [427.8, 374.1, 63.2, 62.9, 15.0]  # ours+ED
  - file: clock_motion.png
    note: "A motion-blurred clock: neither detector finds its face, so it is not labelled."
    ellipses: []
  - file: grass.png
    note: "Grass texture: no ellipse."
    ellipses: []
  - file: brick.png
    note: "A brick wall: no ellipse."
    ellipses: []
