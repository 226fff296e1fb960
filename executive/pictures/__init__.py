"""Pictures for people: overlays on captured frames, the clearing plan's picture and the
mission tree's picture. Imports models and skills' blackboard types, matplotlib and OpenCV."""
