# household.yaml -- 27 household test objects for top-down parallel-gripper grasping
# (Franka Panda, max gripper opening 0.08 m), in the spirit of the RT-Grasp paper's
# real-world test set. The simulator builds each object from primitive parts and a
# simple kinematic gripper check decides whether a top-down grasp closes on it.
#
# SCHEMA (all lengths in metres, masses in kilograms, angles in radians)
#
# objects:                list of objects (this file: 27); names must be unique
#   - name:               str, unique; lowercase letters, digits and underscores only
#                         (regex ^[a-z0-9_]+$; used in log file names)
#     category:           str, household category; lowercase letters, digits and underscores
#                         (regex ^[a-z0-9_]+$): mug, cup, screwdriver, scissors, bottle, can,
#                         fruit, ball, box, sponge, toy, marker, spoon, spatula, case, remote,
#                         tape, bowl, brush
#     instruction:        str, OPTIONAL; a hint, given to the model with run --instruction-source object, shown for refinement
#     target_part:        str, OPTIONAL; the name of the part the object is held by (a mug's handle, a bowl's
#                         rim); report counts the successes held by it. It must be the name of one of its parts
#     mass_kg:            float, total object mass, 0.005 <= mass_kg <= 2.0
#     rgba:               [r, g, b, a], four floats each in [0, 1]
#     shape:              list of 1..12 primitive parts, all in the OBJECT frame
#     placements:         list of EXACTLY 5 poses of the object on the table
#
# OBJECT frame: origin on the table surface directly under the object, x/y horizontal,
#   z up. The lowest point over all parts is exactly z = 0 (within 1 mm), i.e. the object
#   rests on the table. Each object fits inside a 0.25 m x 0.25 m footprint (x and y
#   extents of the union of parts, in the object frame; in fact every object fits that
#   square at ANY yaw) and is at most 0.30 m tall.
#
# Part types (exactly these keys, no others; pos is always the CENTRE of the part). Every part may
# also carry a name (name: handle, body, rim, lid, blade, ...; lowercase letters, digits and _; names
# may repeat): each trial records the named parts the fingers held at the end of the hold.
#   {type: box,      size: [sx, sy, sz], pos: [x, y, z]}
#       size = FULL edge lengths along object x, y, z; lowest point = z - sz/2
#   {type: cylinder, radius: r, height: h, pos: [x, y, z], axis: "x"|"y"|"z"}
#       axis is optional, default "z" (upright); height is the full length along the axis.
#       axis "z": lowest point = z - h/2;  axis "x" or "y" (lying): lowest point = z - r
#       (axis values are quoted so that YAML-1.1 parsers never read "y" as a boolean)
#   {type: sphere,   radius: r, pos: [x, y, z]}
#       lowest point = z - r
#   {type: hollow_cylinder, radius: r, height: h, wall: w, floor: f, pos: [x, y, z]}
#       an upright cylinder open at the top (a bowl, a pot): outer radius r, a wall w thick and a
#       floor f thick (each >= 0.003, and at least 0.005 less than r and h); lowest point = z - h/2
#   Every size (each box edge, each radius, each height) is > 0.005 m.
#
# placements: each entry {x: float, y: float, yaw: float} in the TABLE frame:
#   x, y = position of the object-frame origin on the table, |x| <= 0.12, |y| <= 0.12;
#   yaw = rotation of the object frame about table z, |yaw| <= 3.1416.
#   The 5 placements of an object are distinct: any two are at least 0.01 m apart and
#   differ in yaw by at least 0.05 rad.
#
# Graspability: 25 of 27 objects have a part narrower than 0.075 m across (in some
# horizontal direction) that a top-down parallel gripper can close on. Two are wider than the
# 0.08 m opening in every direction at their body, as real ones are: red_mug (its handle is
# the way to hold it) and small_bowl (a hollow bowl: one finger inside, one outside its rim).
# Thin flat items (scissors, spoon, spatula) use 6-12 mm thickness because every part
# size must exceed 5 mm.

objects:
  - name: blue_cup
    category: cup
    instruction: "Grasp the blue plastic cup around its middle."
    mass_kg: 0.05
    rgba: [0.15, 0.35, 0.85, 1.00]
    shape:
      - {name: base, type: cylinder, radius: 0.032, height: 0.05, pos: [0.0, 0.0, 0.025]}
      - {name: body, type: cylinder, radius: 0.037, height: 0.06, pos: [0.0, 0.0, 0.08]}
    placements:
      - {x: -0.045, y: 0.082, yaw: -2.78}
      - {x: -0.080, y: 0.008, yaw: 2.73}
      - {x: 0.001, y: -0.013, yaw: 0.56}
      - {x: 0.057, y: -0.074, yaw: -0.46}
      - {x: -0.055, y: -0.090, yaw: -1.04}
  - name: paper_cup
    category: cup
    instruction: "Pick up the empty paper cup without crushing it."
    mass_kg: 0.01
    rgba: [0.96, 0.94, 0.88, 1.00]
    shape:
      - {name: base, type: cylinder, radius: 0.028, height: 0.04, pos: [0.0, 0.0, 0.02]}
      - {name: body, type: cylinder, radius: 0.036, height: 0.055, pos: [0.0, 0.0, 0.0675]}
    placements:
      - {x: -0.001, y: 0.079, yaw: -1.10}
      - {x: -0.067, y: -0.068, yaw: 1.08}
      - {x: 0.065, y: -0.071, yaw: 1.63}
      - {x: 0.106, y: 0.025, yaw: -0.54}
      - {x: -0.076, y: 0.054, yaw: -2.52}
  - name: red_mug
    category: mug
    instruction: "Pick up the red mug by its handle."
    target_part: handle
    mass_kg: 0.32
    rgba: [0.80, 0.10, 0.10, 1.00]
    shape:
      - {name: body, type: cylinder, radius: 0.04, height: 0.1, pos: [0.0, 0.0, 0.05]}
      - {name: handle, type: box, size: [0.018, 0.012, 0.065], pos: [0.049, 0.0, 0.0525]}
    placements:
      - {x: 0.102, y: 0.062, yaw: -1.20}
      - {x: 0.049, y: -0.062, yaw: -2.36}
      - {x: -0.093, y: 0.088, yaw: 0.74}
      - {x: 0.014, y: 0.049, yaw: 2.78}
      - {x: -0.088, y: -0.021, yaw: 1.66}
  - name: screwdriver
    category: screwdriver
    instruction: "Grasp the screwdriver by its handle, never the tip."
    target_part: handle
    mass_kg: 0.09
    rgba: [0.95, 0.75, 0.10, 1.00]
    shape:
      - {name: handle, type: cylinder, radius: 0.0125, height: 0.09, pos: [-0.055, 0.0, 0.0125], axis: "x"}
      - {name: collar, type: cylinder, radius: 0.009, height: 0.015, pos: [-0.0025, 0.0, 0.009], axis: "x"}
      - {name: shaft, type: cylinder, radius: 0.006, height: 0.095, pos: [0.0525, 0.0, 0.006], axis: "x"}
    placements:
      - {x: 0.099, y: 0.106, yaw: 2.83}
      - {x: -0.012, y: 0.082, yaw: -2.66}
      - {x: -0.074, y: 0.018, yaw: 0.89}
      - {x: 0.097, y: -0.076, yaw: -1.16}
      - {x: -0.093, y: 0.093, yaw: -1.79}
  - name: scissors
    category: scissors
    instruction: "Pick up the scissors by the finger rings, not the blades."
    target_part: ring
    mass_kg: 0.08
    rgba: [0.95, 0.45, 0.05, 1.00]
    shape:
      - {name: blade, type: box, size: [0.12, 0.01, 0.006], pos: [0.06, 0.005, 0.003]}
      - {name: blade, type: box, size: [0.12, 0.01, 0.006], pos: [0.06, -0.005, 0.003]}
      - {name: ring, type: cylinder, radius: 0.02, height: 0.008, pos: [-0.022, 0.021, 0.004]}
      - {name: ring, type: cylinder, radius: 0.02, height: 0.008, pos: [-0.022, -0.021, 0.004]}
    placements:
      - {x: 0.075, y: 0.061, yaw: -0.46}
      - {x: -0.062, y: 0.081, yaw: 1.51}
      - {x: 0.095, y: -0.050, yaw: -1.79}
      - {x: -0.063, y: -0.035, yaw: 2.76}
      - {x: 0.008, y: -0.082, yaw: 0.28}
  - name: water_bottle
    category: bottle
    instruction: "Grasp the water bottle around its body and keep it upright."
    mass_kg: 0.52
    rgba: [0.55, 0.80, 0.95, 0.70]
    shape:
      - {name: body, type: cylinder, radius: 0.033, height: 0.17, pos: [0.0, 0.0, 0.085]}
      - {name: shoulder, type: cylinder, radius: 0.022, height: 0.02, pos: [0.0, 0.0, 0.18]}
      - {name: neck, type: cylinder, radius: 0.0135, height: 0.025, pos: [0.0, 0.0, 0.2025]}
      - {name: cap, type: cylinder, radius: 0.015, height: 0.015, pos: [0.0, 0.0, 0.2225]}
    placements:
      - {x: -0.055, y: 0.077, yaw: -1.80}
      - {x: 0.070, y: 0.063, yaw: 2.37}
      - {x: -0.090, y: -0.105, yaw: 2.98}
      - {x: 0.081, y: -0.077, yaw: 0.92}
      - {x: -0.077, y: -0.022, yaw: 0.32}
  - name: soda_can
    category: can
    instruction: "Pick up the soda can without tipping it over."
    mass_kg: 0.37
    rgba: [0.30, 0.70, 0.25, 1.00]
    shape:
      - {name: body, type: cylinder, radius: 0.033, height: 0.11, pos: [0.0, 0.0, 0.055]}
      - {name: lid, type: cylinder, radius: 0.027, height: 0.012, pos: [0.0, 0.0, 0.116]}
    placements:
      - {x: 0.018, y: 0.096, yaw: -1.99}
      - {x: -0.044, y: -0.057, yaw: 1.64}
      - {x: -0.060, y: 0.097, yaw: 0.62}
      - {x: 0.064, y: -0.003, yaw: -0.43}
      - {x: 0.106, y: 0.086, yaw: 2.81}
  - name: apple
    category: fruit
    instruction: "Pick up the apple gently."
    mass_kg: 0.18
    rgba: [0.65, 0.05, 0.12, 1.00]
    shape:
      - {name: body, type: sphere, radius: 0.036, pos: [0.0, 0.0, 0.036]}
      - {name: stem, type: cylinder, radius: 0.006, height: 0.014, pos: [0.0, 0.0, 0.075]}
    placements:
      - {x: -0.014, y: -0.108, yaw: 1.62}
      - {x: 0.086, y: 0.000, yaw: -2.58}
      - {x: -0.075, y: -0.057, yaw: 0.75}
      - {x: 0.005, y: 0.075, yaw: -0.35}
      - {x: 0.014, y: -0.019, yaw: 2.44}
  - name: orange
    category: fruit
    instruction: "Grasp the orange."
    mass_kg: 0.2
    rgba: [1.00, 0.55, 0.00, 1.00]
    shape:
      - {name: body, type: sphere, radius: 0.037, pos: [0.0, 0.0, 0.037]}
    placements:
      - {x: -0.045, y: 0.100, yaw: 1.89}
      - {x: 0.003, y: -0.022, yaw: -0.28}
      - {x: -0.045, y: -0.089, yaw: -0.81}
      - {x: 0.061, y: 0.097, yaw: -2.51}
      - {x: 0.105, y: -0.071, yaw: -1.93}
  - name: banana
    category: fruit
    instruction: "Pick up the banana by its middle."
    target_part: middle
    mass_kg: 0.12
    rgba: [0.95, 0.80, 0.30, 1.00]
    shape:
      - {name: end, type: cylinder, radius: 0.017, height: 0.07, pos: [-0.06, 0.015, 0.017], axis: "x"}
      - {name: middle, type: cylinder, radius: 0.017, height: 0.07, pos: [0.0, 0.0, 0.017], axis: "x"}
      - {name: end, type: cylinder, radius: 0.017, height: 0.07, pos: [0.06, 0.015, 0.017], axis: "x"}
      - {name: stem, type: cylinder, radius: 0.006, height: 0.025, pos: [0.1075, 0.022, 0.017], axis: "x"}
    placements:
      - {x: -0.056, y: 0.049, yaw: -3.03}
      - {x: -0.108, y: 0.108, yaw: -1.61}
      - {x: 0.065, y: -0.103, yaw: 0.96}
      - {x: 0.026, y: -0.036, yaw: -2.44}
      - {x: -0.104, y: -0.031, yaw: 1.46}
  - name: lemon
    category: fruit
    instruction: "Pick up the lemon."
    mass_kg: 0.1
    rgba: [0.98, 0.92, 0.10, 1.00]
    shape:
      - {name: body, type: sphere, radius: 0.028, pos: [-0.008, 0.0, 0.028]}
      - {name: body, type: sphere, radius: 0.028, pos: [0.008, 0.0, 0.028]}
      - {name: tip, type: sphere, radius: 0.007, pos: [-0.038, 0.0, 0.028]}
      - {name: tip, type: sphere, radius: 0.007, pos: [0.038, 0.0, 0.028]}
    placements:
      - {x: 0.035, y: -0.054, yaw: 1.66}
      - {x: -0.082, y: -0.033, yaw: -2.07}
      - {x: -0.011, y: 0.098, yaw: 2.55}
      - {x: -0.010, y: 0.028, yaw: 0.36}
      - {x: 0.105, y: 0.093, yaw: -0.93}
  - name: tennis_ball
    category: ball
    instruction: "Pick up the tennis ball."
    mass_kg: 0.058
    rgba: [0.78, 1.00, 0.15, 1.00]
    shape:
      - {name: body, type: sphere, radius: 0.0335, pos: [0.0, 0.0, 0.0335]}
    placements:
      - {x: 0.093, y: 0.013, yaw: -0.21}
      - {x: -0.069, y: -0.002, yaw: 0.91}
      - {x: 0.048, y: -0.110, yaw: 1.99}
      - {x: 0.008, y: 0.033, yaw: 2.59}
      - {x: -0.101, y: 0.100, yaw: -2.19}
  - name: toothpaste_box
    category: box
    instruction: "Pick up the toothpaste box by its middle."
    mass_kg: 0.15
    rgba: [0.92, 0.96, 1.00, 1.00]
    shape:
      - {name: body, type: box, size: [0.19, 0.04, 0.04], pos: [0.0, 0.0, 0.02]}
    placements:
      - {x: -0.055, y: -0.084, yaw: 2.80}
      - {x: 0.058, y: -0.094, yaw: 0.63}
      - {x: -0.039, y: 0.014, yaw: 1.44}
      - {x: -0.003, y: 0.079, yaw: -2.13}
      - {x: 0.096, y: 0.103, yaw: -0.97}
  - name: juice_box
    category: box
    instruction: "Pick up the juice carton standing on the table."
    mass_kg: 0.22
    rgba: [0.85, 0.20, 0.35, 1.00]
    shape:
      - {name: body, type: box, size: [0.063, 0.04, 0.105], pos: [0.0, 0.0, 0.0525]}
    placements:
      - {x: -0.040, y: 0.097, yaw: -0.04}
      - {x: -0.029, y: 0.023, yaw: -1.30}
      - {x: 0.063, y: -0.046, yaw: 3.04}
      - {x: 0.100, y: 0.074, yaw: -2.01}
      - {x: -0.090, y: -0.015, yaw: 1.38}
  - name: tissue_pack
    category: box
    instruction: "Lift the pocket pack of tissues."
    mass_kg: 0.03
    rgba: [0.55, 0.82, 0.62, 1.00]
    shape:
      - {name: body, type: box, size: [0.105, 0.053, 0.025], pos: [0.0, 0.0, 0.0125]}
    placements:
      - {x: -0.079, y: -0.101, yaw: 2.93}
      - {x: -0.039, y: 0.020, yaw: -2.75}
      - {x: 0.058, y: -0.073, yaw: 0.71}
      - {x: 0.087, y: 0.099, yaw: -1.53}
      - {x: -0.098, y: 0.084, yaw: -2.04}
  - name: sponge
    category: sponge
    instruction: "Pick up the kitchen sponge."
    mass_kg: 0.02
    rgba: [0.15, 0.55, 0.20, 1.00]
    shape:
      - {name: body, type: box, size: [0.09, 0.06, 0.025], pos: [0.0, 0.0, 0.0125]}
      - {name: scrubber, type: box, size: [0.09, 0.06, 0.008], pos: [0.0, 0.0, 0.029]}
    placements:
      - {x: -0.078, y: -0.085, yaw: 2.83}
      - {x: -0.014, y: 0.052, yaw: -2.56}
      - {x: 0.087, y: -0.021, yaw: -0.91}
      - {x: -0.009, y: -0.022, yaw: 1.68}
      - {x: 0.109, y: 0.096, yaw: -1.57}
  - name: toy_car
    category: toy
    instruction: "Pick up the toy car by its body, not the wheels."
    target_part: body
    mass_kg: 0.15
    rgba: [0.55, 0.25, 0.75, 1.00]
    shape:
      - {name: body, type: box, size: [0.1, 0.045, 0.025], pos: [0.0, 0.0, 0.0225]}
      - {name: cabin, type: box, size: [0.05, 0.04, 0.02], pos: [-0.005, 0.0, 0.045]}
      - {name: wheels, type: cylinder, radius: 0.011, height: 0.052, pos: [0.032, 0.0, 0.011], axis: "y"}
      - {name: wheels, type: cylinder, radius: 0.011, height: 0.052, pos: [-0.032, 0.0, 0.011], axis: "y"}
    placements:
      - {x: -0.008, y: -0.087, yaw: 2.94}
      - {x: -0.073, y: 0.038, yaw: -2.10}
      - {x: -0.007, y: -0.013, yaw: -0.59}
      - {x: 0.095, y: -0.099, yaw: 1.64}
      - {x: 0.082, y: 0.093, yaw: 2.23}
  - name: rubber_duck
    category: toy
    instruction: "Pick up the rubber duck."
    mass_kg: 0.04
    rgba: [1.00, 0.85, 0.00, 1.00]
    shape:
      - {name: body, type: sphere, radius: 0.032, pos: [0.0, 0.0, 0.032]}
      - {name: head, type: sphere, radius: 0.02, pos: [0.02, 0.0, 0.072]}
      - {name: beak, type: box, size: [0.015, 0.012, 0.008], pos: [0.045, 0.0, 0.07]}
    placements:
      - {x: 0.062, y: 0.066, yaw: 1.44}
      - {x: 0.051, y: -0.021, yaw: -1.77}
      - {x: 0.079, y: -0.092, yaw: -0.13}
      - {x: -0.086, y: 0.074, yaw: 0.48}
      - {x: -0.075, y: -0.031, yaw: -0.98}
  - name: toy_block
    category: toy
    instruction: "Pick up the wooden toy block."
    mass_kg: 0.07
    rgba: [0.10, 0.65, 0.60, 1.00]
    shape:
      - {name: body, type: box, size: [0.05, 0.05, 0.05], pos: [0.0, 0.0, 0.025]}
    placements:
      - {x: 0.104, y: -0.058, yaw: 2.69}
      - {x: -0.054, y: 0.070, yaw: -0.00}
      - {x: 0.106, y: 0.081, yaw: 1.16}
      - {x: -0.080, y: -0.087, yaw: -2.30}
      - {x: -0.099, y: -0.011, yaw: -0.54}
  - name: marker
    category: marker
    instruction: "Pick up the marker pen."
    mass_kg: 0.015
    rgba: [0.05, 0.05, 0.05, 1.00]
    shape:
      - {name: barrel, type: cylinder, radius: 0.009, height: 0.09, pos: [-0.015, 0.0, 0.009], axis: "x"}
      - {name: cap, type: cylinder, radius: 0.0105, height: 0.05, pos: [0.05, 0.0, 0.0105], axis: "x"}
    placements:
      - {x: -0.001, y: 0.063, yaw: 1.76}
      - {x: -0.045, y: -0.039, yaw: -0.79}
      - {x: 0.033, y: -0.054, yaw: 0.43}
      - {x: 0.088, y: 0.110, yaw: -1.35}
      - {x: -0.100, y: 0.011, yaw: -2.70}
  - name: spoon
    category: spoon
    instruction: "Pick up the spoon by its handle."
    target_part: handle
    mass_kg: 0.04
    rgba: [0.75, 0.76, 0.80, 1.00]
    shape:
      - {name: handle, type: box, size: [0.12, 0.012, 0.006], pos: [-0.03, 0.0, 0.003]}
      - {name: bowl, type: cylinder, radius: 0.02, height: 0.008, pos: [0.05, 0.0, 0.004]}
    placements:
      - {x: -0.050, y: -0.054, yaw: 0.01}
      - {x: 0.009, y: 0.048, yaw: 2.74}
      - {x: 0.019, y: -0.081, yaw: -2.90}
      - {x: -0.093, y: 0.069, yaw: 1.51}
      - {x: 0.091, y: 0.074, yaw: -1.90}
  - name: wooden_spatula
    category: spatula
    instruction: "Grasp the wooden spatula by its handle."
    target_part: handle
    mass_kg: 0.06
    rgba: [0.76, 0.58, 0.36, 1.00]
    shape:
      - {name: handle, type: box, size: [0.16, 0.02, 0.012], pos: [-0.04, 0.0, 0.006]}
      - {name: blade, type: box, size: [0.08, 0.06, 0.008], pos: [0.08, 0.0, 0.004]}
    placements:
      - {x: -0.040, y: -0.067, yaw: 3.00}
      - {x: 0.025, y: -0.006, yaw: -0.11}
      - {x: 0.082, y: 0.083, yaw: 0.88}
      - {x: 0.066, y: -0.087, yaw: -0.66}
      - {x: -0.022, y: 0.081, yaw: 2.35}
  - name: glasses_case
    category: case
    instruction: "Pick up the glasses case."
    mass_kg: 0.08
    rgba: [0.32, 0.20, 0.12, 1.00]
    shape:
      - {name: base, type: box, size: [0.155, 0.06, 0.025], pos: [0.0, 0.0, 0.0125]}
      - {name: lid, type: box, size: [0.145, 0.05, 0.015], pos: [0.0, 0.0, 0.0325]}
    placements:
      - {x: 0.071, y: -0.083, yaw: 0.23}
      - {x: 0.027, y: -0.017, yaw: 1.06}
      - {x: 0.073, y: 0.056, yaw: -0.62}
      - {x: -0.047, y: -0.079, yaw: 1.78}
      - {x: -0.027, y: 0.056, yaw: 2.66}
  - name: remote_control
    category: remote
    instruction: "Pick up the TV remote control."
    mass_kg: 0.12
    rgba: [0.22, 0.22, 0.26, 1.00]
    shape:
      - {name: body, type: box, size: [0.18, 0.045, 0.02], pos: [0.0, 0.0, 0.01]}
      - {name: buttons, type: box, size: [0.05, 0.03, 0.006], pos: [0.04, 0.0, 0.023]}
      - {name: button, type: cylinder, radius: 0.006, height: 0.006, pos: [0.075, 0.0, 0.023]}
    placements:
      - {x: -0.102, y: -0.077, yaw: -2.09}
      - {x: -0.043, y: 0.065, yaw: -2.80}
      - {x: -0.011, y: -0.016, yaw: -1.15}
      - {x: 0.054, y: -0.097, yaw: 0.86}
      - {x: 0.069, y: 0.044, yaw: 1.91}
  - name: tape_roll
    category: tape
    instruction: "Pick up the roll of masking tape."
    mass_kg: 0.12
    rgba: [0.90, 0.82, 0.62, 1.00]
    shape:
      - {name: body, type: cylinder, radius: 0.033, height: 0.024, pos: [0.0, 0.0, 0.012]}
    placements:
      - {x: -0.083, y: 0.021, yaw: 2.20}
      - {x: 0.007, y: -0.021, yaw: 1.35}
      - {x: -0.034, y: 0.091, yaw: -2.12}
      - {x: 0.085, y: 0.019, yaw: -3.01}
      - {x: -0.038, y: -0.088, yaw: 0.45}
  - name: small_bowl
    category: bowl
    instruction: "Pick up the small ceramic bowl by its rim."
    target_part: rim
    mass_kg: 0.25
    rgba: [0.75, 0.40, 0.25, 1.00]
    shape:
      - {name: foot, type: cylinder, radius: 0.04, height: 0.01, pos: [0.0, 0.0, 0.005]}
      - {name: rim, type: hollow_cylinder, radius: 0.065, height: 0.05, wall: 0.006, floor: 0.006, pos: [0.0, 0.0, 0.035]}
    placements:
      - {x: 0.090, y: 0.099, yaw: -1.12}
      - {x: -0.005, y: 0.069, yaw: 0.75}
      - {x: -0.092, y: -0.067, yaw: 2.93}
      - {x: 0.035, y: -0.099, yaw: 1.71}
      - {x: -0.067, y: -0.001, yaw: -0.56}
  - name: hairbrush
    category: brush
    instruction: "Grasp the hairbrush by its handle, not the bristles."
    target_part: handle
    mass_kg: 0.09
    rgba: [0.95, 0.55, 0.70, 1.00]
    shape:
      - {name: handle, type: box, size: [0.12, 0.028, 0.018], pos: [-0.05, 0.0, 0.009]}
      - {name: pad, type: box, size: [0.09, 0.055, 0.015], pos: [0.06, 0.0, 0.0075]}
      - {name: bristles, type: box, size: [0.1, 0.065, 0.012], pos: [0.06, 0.0, 0.021]}
    placements:
      - {x: 0.075, y: 0.092, yaw: -0.51}
      - {x: 0.071, y: 0.014, yaw: -1.83}
      - {x: -0.005, y: 0.018, yaw: 1.54}
      - {x: -0.098, y: -0.082, yaw: 2.96}
      - {x: -0.027, y: -0.056, yaw: 0.31}
