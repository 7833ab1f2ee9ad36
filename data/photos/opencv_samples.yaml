# Hand-labelled ellipses in photographs from Debian's opencv-doc package (its examples/ folder;
# `make eval-photos` installs it). Read by `alight eval ellipses` (src/perception/photo_eval.h).
#
# How they were labelled (session 10): both detectors ran on every picture, their ellipses were
# merged (IoU >= 0.8; the mean of the two where both found one) and drawn numbered
# (`alight eval ellipses --draft`); each was then judged by eye. Kept as truth: the outline of a
# round object or print, whole in the picture. Ignored (a detection there counts neither way):
# highlights, outlines cut by the border or by other objects, and structures whose outline
# cannot be told (eyes, ornaments, shirt patterns). Every other detection is false. Objects that
# neither detector found are not labelled (the notes say where), so recall here is relative to
# what either found. Pictures too ambiguous to judge were left out: graf1 (graffiti), butterfly
# (wing patterns), board (a circuit board at 1 px per via), sudoku and the scene texts (letters).
# Ellipses: [cx, cy, a, b, theta_deg], image pixels (origin at the top-left pixel's centre,
# a >= b semi-axes, theta from x toward y).
source_dir: /usr/share/doc/opencv-doc/examples
min_iou: 0.8
images:
  - file: data/smarties.png
    note: "15 candies seen from above; the 12 whole ones labelled. The two cut by the bottom border and the specular highlights are ignored."
    ellipses:
      - [219.2, 306.0, 28.7, 27.5, 25.8]  # ours+ED
      - [294.0, 320.1, 28.0, 27.1, 27.3]  # ours+ED
      - [134.2, 327.1, 27.5, 27.0, 44.5]  # ours+ED
      - [377.0, 81.4, 26.8, 26.7, -38.0]  # ours+ED
      - [151.6, 271.5, 27.3, 26.7, 42.3]  # ours+ED
      - [347.3, 237.8, 26.9, 26.6, -19.9]  # ours+ED
      - [268.6, 117.3, 26.6, 26.5, -30.7]  # ours+ED
      - [205.0, 211.1, 26.7, 26.3, 40.6]  # ours+ED
      - [33.1, 228.4, 26.5, 25.7, 11.8]  # ours+ED
      - [386.9, 170.2, 27.1, 26.6, 21.0]  # ours+ED
      - [288.7, 213.8, 28.0, 26.0, 7.1]  # ours+ED
      - [99.0, 259.6, 27.6, 27.3, -43.1]  # ours+ED
    ignore:
      - [239.5, 308.7, 5.8, 5.6, 47.9]  # ours
      - [150.3, 324.6, 6.3, 5.7, 11.9]  # ours+ED
      - [77.3, 360.7, 24.3, 24.3, 0.0]  # ED
      - [310.4, 317.8, 5.6, 5.6, 0.0]  # ED
      - [115.6, 257.2, 4.5, 4.1, 68.6]  # ED
  - file: data/stuff.jpg
    note: "Objects on a table: the white disc, the black lid's top and the small round token are labelled; the lid's lower rim (a partial outline) is ignored. The pencil and the lighter hold no ellipse."
    ellipses:
      - [395.3, 185.4, 58.8, 58.2, -43.7]  # ours+ED
      - [227.5, 56.3, 39.4, 35.2, 64.8]  # ours+ED
      - [208.8, 306.6, 20.0, 19.3, 6.6]  # ours+ED
    ignore:
      - [243.2, 74.1, 31.7, 31.7, 0.0]  # ED
  - file: data/basketball1.png
    note: "Two men and a ball. The ball is motion-blurred and found by neither detector: not labelled. Round blobs of the flowered shirt are ignored."
    ellipses: []
    ignore:
      - [517.6, 286.0, 9.3, 8.0, 35.9]  # ours
      - [581.6, 385.1, 4.7, 3.1, 50.2]  # ours
      - [513.8, 262.1, 15.7, 12.5, 39.1]  # ours
      - [603.7, 221.6, 7.9, 7.3, -88.7]  # ours
      - [596.9, 202.2, 10.9, 10.1, 55.9]  # ours
      - [621.4, 170.7, 5.5, 3.0, 49.9]  # ED
  - file: data/basketball2.png
    note: "The same scene; the ball is motion-blurred, not labelled. Elbow, ear and shirt patterns hold no ellipse."
    ellipses: []
  - file: data/messi5.jpg
    note: "A footballer and the ball; the ball (bottom right, about 25 px) is found by neither detector and not labelled. The blurred crowd holds no ellipse."
    ellipses: []
  - file: data/box_in_scene.png
    note: "Boxes in a bin: the round emblem on the rice box is labelled; a round print on the plastic bag is ignored. The pasta box's artwork holds no ellipse."
    ellipses:
      - [305.6, 208.1, 21.2, 21.2, 0.0]  # ED
    ignore:
      - [60.7, 345.1, 12.1, 11.1, -25.8]  # ours+ED
  - file: data/fruits.jpg
    note: "Cut citrus fruit and a kiwi, all cut by the border or by each other: nothing labelled."
    ellipses: []
  - file: data/home.jpg
    note: "A building's facade seen from below: its round ornaments are too small to tell and are ignored."
    ellipses: []
    ignore:
      - [327.0, 255.4, 16.2, 9.4, 3.0]  # ours
      - [469.2, 152.4, 6.8, 5.2, 25.8]  # ours
      - [479.5, 217.4, 11.8, 7.9, 79.6]  # ED
  - file: data/aero1.jpg
    note: "A city from the air: no ellipse."
    ellipses: []
  - file: alphamat/input_images/plant.jpg
    note: "A potted plant: no ellipse."
    ellipses: []
  - file: data/left01.jpg
    note: "A man holding a chessboard: the computer mouse and a shirt button are ignored."
    ellipses: []
    ignore:
      - [361.7, 324.5, 8.1, 5.2, 57.5]  # ours
      - [198.6, 315.4, 26.9, 18.1, 9.1]  # ED
  - file: data/chicky_512.png
    note: "A dog's face: the two eyes are labelled; a larger circle around one eye is ignored."
    ellipses:
      - [334.4, 154.6, 11.0, 10.2, -37.4]  # ours+ED
      - [198.6, 120.2, 10.8, 9.5, -31.3]  # ours+ED
    ignore:
      - [338.3, 155.9, 17.1, 17.1, 0.0]  # ED
  - file: data/pca_test1.jpg
    note: "Bars on a light table and three screws on its frame (labelled; the inner rim of one screw is ignored)."
    ellipses:
      - [714.4, 172.5, 11.0, 10.3, 40.1]  # ours
      - [720.8, 256.3, 11.4, 10.8, -0.7]  # ours
      - [727.5, 343.1, 11.9, 11.3, 42.0]  # ours+ED
    ignore:
      - [720.0, 256.9, 7.9, 7.9, 0.0]  # ED
  - file: data/baboon.jpg
    note: "A mandrill's face: its eyes' outlines are ambiguous (iris or lids) and are ignored."
    ellipses: []
    ignore:
      - [175.6, 58.3, 7.2, 4.7, -5.4]  # ours
      - [176.9, 59.3, 20.4, 16.5, 0.9]  # ours
      - [174.1, 62.2, 24.3, 13.6, -1.2]  # ED
      - [339.2, 54.6, 18.8, 18.8, 0.0]  # ED
      - [328.4, 58.4, 18.5, 13.1, 20.5]  # ED
  - file: data/rubberwhale1.png
    note: "Toys: a large disc, its hole, and two more discs are labelled; the rubber whale's eye, an elongated eraser and a second fit of the hole are ignored."
    ellipses:
      - [224.8, 284.9, 78.1, 61.8, -1.3]  # ED
      - [223.2, 280.7, 26.1, 19.1, -14.1]  # ours
      - [127.6, 348.1, 55.0, 55.0, 0.0]  # ED
      - [50.5, 270.2, 29.5, 29.5, 0.0]  # ED
    ignore:
      - [107.0, 160.6, 45.7, 17.5, 8.9]  # ours+ED
      - [245.5, 115.9, 16.3, 13.2, -13.8]  # ours
      - [225.6, 289.5, 28.9, 28.9, 0.0]  # ED
      - [253.7, 133.4, 8.0, 8.0, 0.0]  # ED
  - file: data/squirrel_cls.jpg
    note: "A squirrel: its eye and ear are ambiguous and ignored."
    ellipses: []
    ignore:
      - [313.2, 166.3, 11.8, 10.5, 17.1]  # ours
      - [272.2, 158.4, 10.5, 7.9, 53.4]  # ours
      - [314.4, 165.1, 9.5, 7.9, 11.2]  # ED
  - file: data/orange.jpg
    note: "A single orange filling the frame, cut by the border: nothing labelled."
    ellipses: []
  - file: data/apple.jpg
    note: "A single apple filling the frame: nothing labelled."
    ellipses: []
  - file: hfs/data/000.jpg
    note: "A landscape: no ellipse."
    ellipses: []
  - file: hfs/data/001.jpg
    note: "A landscape: no ellipse."
    ellipses: []
  - file: data/licenseplate_motion.jpg
    note: "A motion-blurred car: no ellipse found, none labelled."
    ellipses: []
