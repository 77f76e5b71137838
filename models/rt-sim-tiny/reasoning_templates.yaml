# Reasoning templates for the RT-Grasp dataset (rtgrasp_robot/dataset/reasoning_templates.yaml).
#
# What this file is
#   Following the RT-Grasp paper, the model answers a grasp request with a short "reasoning
#   phase" followed by a grasp pose. This file holds, per household object category, a set of
#   reasoning templates written for this project. Each template describes the object's shape and
#   structure in general terms and gives a general grasp strategy for a top-down parallel-jaw
#   gripper (Franka Hand, maximum opening about 8 cm).
#
# How it is used
#   rtgrasp_robot/dataset/templates.py loads this file. For every sample of the "rt" variant the
#   dataset builder draws ONE template at random for the category of the image's object (the
#   category comes from the reviewed object map CSV), then appends a sentence saying where the
#   part to grasp lies in the image, then the pose. Because position and pose are appended by the
#   builder, templates must NOT mention image positions, coordinates, numbers or angles, and must
#   contain no placeholders. Every category used in the object map must exist here.
#
# Schema
#   format: rtgrasp-reasoning-templates/1
#   categories:
#     <key>:              # lowercase letters, digits and underscores only
#       - "<template>"    # plain ASCII, double-quoted, 2 to 4 sentences, 25 to 70 words
#       - "..."           # at least 6 distinct phrasings per category
#
#   Each template (a) names or describes the object type, (b) describes its shape or structure,
#   and (c) gives a grasp strategy for a top-down parallel gripper: which part to grasp and how to
#   orient the fingers relative to the object's axis.
#
# Review
#   Every template was reviewed for correctness: the strategy must be physically sensible for a
#   top-down parallel gripper with an 8 cm opening. Safety and sense rules applied throughout:
#   knives and scissors by the handle(s), never the blade; screwdrivers by the handle, never the
#   tip; mugs and cups by the handle or the rim; bottles around the neck or across a narrow body;
#   plates, boards and other flat wide objects by the rim or edge; bowls by the rim; fruit and
#   vegetables across the narrowest width near the middle; shoes by the heel counter or the rim
#   of the opening; long-handled tools by the handle near the centre of mass; cables by the plug
#   or a thick part; glasses by the bridge or a temple arm, never the lenses; light bulbs gently
#   around the base or neck. Wide objects are never spanned across a dimension that would exceed
#   the gripper opening.

format: rtgrasp-reasoning-templates/1
categories:
  # ---------------------------------------------------------------- kitchen: containers
  mug:
    - "The object is a mug: a cylindrical body with a closed base and a loop handle on one side. Grasp it by the handle, lowering the gripper so the fingers close across the handle loop, or pinch the rim with one finger inside and one outside the wall."
    - "This is a mug. Mugs differ in colour, pattern and material, but they all share a hollow cylindrical body and a side handle. The general strategy is to close the fingers across the handle, which is thin enough for the gripper and keeps the fingers away from the contents."
    - "Mugs usually have a round open mouth, a thick ceramic wall and a curved handle attached to the side. A secure top-down grasp takes the upper edge of the wall between the fingers, with the closing direction running through the wall, or closes across the handle where it meets the body."
    - "A mug is a short, heavy cup with a handle. Because its body is often wider than the gripper can open, avoid grasping across the whole body; instead grasp the handle with the fingers closing across its thickness, or straddle the rim so the jaws squeeze the wall."
    - "Here the target is a mug, a hollow cylinder with a thick rim and a looped handle. Approach from above, align the jaws so they close across the handle bar, and grip firmly. If the handle cannot be reached, grasp the rim by pinching the wall between the fingers."
    - "Whatever its decoration, this mug consists of a cup-shaped body and a handle sticking out from its side. The handle is the natural grasp point: bring the fingers down on both sides of it and close across its narrow cross-section. The rim is a good alternative."
  cup:
    - "The object is a cup: a hollow, open container, usually tapered and sometimes without a handle. Grasp it by the upper edge, placing one finger inside and one outside the wall so the jaws pinch the rim, or close across the handle if it has one."
    - "Cups vary in colour, design and material, but they share a round opening and a thin wall. The general strategy is to grasp them by the handle or by the rim, closing the fingers across the wall rather than trying to span the full body."
    - "This is a cup, a small drinking vessel with a circular rim and a narrower base. If the body is narrow, the gripper can close across it just below the rim; otherwise pinch the rim itself, with the closing direction passing through the wall."
    - "A cup is a light container whose widest part is normally its rim. Lower the open gripper so that the fingers straddle the edge of the wall, then close gently to avoid crushing thin plastic or paper. A handle, if present, can be grasped across its thickness instead."
    - "Here is a cup. Its body is a thin-walled cylinder or truncated cone, open at its upper end. A top-down grasp on the rim works best: align the fingers so they close across the wall at a single point on the edge, keeping the grip firm but gentle."
    - "The target is a cup with a rounded body and an open mouth. Grasp it near the upper edge, where the wall is easiest to reach from above, and close the fingers across the rim. Avoid pushing down inside the cup or grasping the base."
  bottle:
    - "The object is a bottle: a tall cylindrical body that narrows into a neck and a cap. Grasp it around the neck, closing the fingers across the neck's diameter, which is always narrow enough for the gripper and lies on the bottle's axis."
    - "Bottles come in many sizes, colours and materials, but they share a long body, a shoulder and a narrow neck. The general strategy is to grasp the neck or cap with the fingers closing across it, or to close across the body if the bottle is slim enough."
    - "This is a bottle, a smooth cylinder with a tapered neck at one end. When it lies on its side, close the gripper across the narrowest part of the body near its middle, perpendicular to the bottle's long axis, so the grasp stays balanced."
    - "A bottle has a rigid or squeezable cylindrical body with a screw cap on its neck. Lying down, it is best grasped across the body near the centre of mass with the fingers closing across its width. Standing up, it is best grasped around the neck from above."
    - "Here the object is a bottle, a container with a round cross-section and a narrow opening. The safest top-down grasp is across the neck, just below the cap, with the jaws aligned across the bottle's axis. A slim body can also be grasped across its middle."
    - "Whether made of glass or plastic, this bottle is a long, round container that is heavier at the base when full. Grasp it across its width rather than along its length, choosing the neck or the narrowest section of the body so the gripper can close fully."
  bowl:
    - "The object is a bowl: a round, open, concave container with a curved wall and a wide rim. It is usually too wide to span, so grasp it by the rim, placing the fingers on either side of the wall and closing across the edge."
    - "Bowls vary in size, colour and material, but they all have a wide circular opening and a sloping wall. The general strategy is to grasp the bowl by its rim, pinching the wall between the fingers with the closing direction passing through the edge."
    - "This is a bowl, a rounded dish with a thin wall and a flat foot. Lower the gripper onto the rim so that one finger goes inside the bowl and the other stays outside, then close to pinch the wall firmly without tilting the bowl."
    - "A bowl is a shallow or deep round vessel whose diameter usually exceeds the gripper opening. Rather than closing around the body, pick a point on the rim and orient the fingers across the rim, so that they grip the thin wall like a clamp."
    - "Here is a bowl with a curved body and a circular edge. Its wall is thin and rigid, which makes the rim the best grasp point. Approach from above, straddle the edge with the open fingers and close across the wall's thickness."
    - "The target is a bowl, an open container shaped like a wide rounded cup without a handle. Grasp the upper edge of the wall, aligning the jaws across the rim at a single point, and avoid pressing on the inside of the bowl or trying to span its full width."
  plate:
    - "The object is a plate: a flat, wide, circular dish with a slightly raised rim. It is far too wide and flat to grasp across the body, so grasp it by the rim, closing the fingers across the edge so they pinch its thickness."
    - "Plates differ in colour, pattern and material, but they are all thin, flat discs with a raised border. The general strategy is to grasp the plate at its edge, with the fingers closing across the raised lip rather than reaching for the flat centre."
    - "This is a plate, a thin round dish lying flat on the surface. Bring the gripper down at the outer edge, orient the fingers across the rim and pinch the raised border, which gives enough material for a stable grasp."
    - "A plate is a broad, low object with very little height, so the only practical grasp point for a top-down gripper is the rim. Align the jaws across the edge so they close on the lip, and grip firmly because plates can be heavy for their thickness."
    - "Here the target is a plate with a flat centre and a curved rim around it. Avoid the flat middle, which offers nothing to hold. Instead, straddle the rim with the fingers and close across it, keeping the grasp close to the outer edge."
    - "The object is a dinner or side plate, a shallow disc of ceramic or plastic. Its only graspable feature from above is the raised outer edge. Position the fingers on both sides of this edge and close across it to lift the plate."
  jar:
    - "The object is a jar: a short, wide cylindrical container with a broad mouth and a screw lid. Grasp it across the lid, or across the body if it fits in the gripper, closing the fingers across the jar's diameter."
    - "Jars vary in size and material, but they share straight walls, a broad opening and a round lid. The general strategy is to grasp the lid or the narrowest section of the body, closing the fingers across its diameter."
    - "This is a jar, a rigid container that is often heavy because of its glass wall and contents. Approach from above and close the gripper across the lid, which is usually slightly narrower than the body and gives a firm grip."
    - "A jar has a cylindrical body, a short neck and a screw-on cap. If it lies on its side, grasp across the body near its middle; if it stands upright, grip the lid by closing the fingers across it."
    - "Here is a jar with a round cross-section and smooth walls. Small jars can be grasped across the body near the centre of mass, while wide jars should be gripped by the lid or the neck, with the jaws closing across it."
    - "The target is a jar, essentially a squat cylinder closed by a lid. Orient the fingers across the jar's axis and grasp the lid or the neck region, gripping firmly since glass surfaces are smooth and slippery."
  can:
    - "The object is a can: a rigid metal cylinder with flat ends and a rolled rim. Grasp it across its body, closing the fingers across the diameter near the middle, since a typical can is narrow enough for the gripper."
    - "Cans come in many labels and sizes, but they are all smooth metal cylinders. The general strategy is to close the fingers across the body perpendicular to its axis, near the centre of mass, so the can does not roll or slip."
    - "This is a can, a short cylindrical container with a sealed lid. When upright, grasp it near its rim by closing the fingers across the can; when lying on its side, grasp across the body at its midpoint."
    - "A can has straight walls and a uniform round cross-section. Place the fingers on opposite sides of the wall and close across the diameter, gripping firmly enough to prevent slipping on the smooth metal surface."
    - "Here the target is a can, a compact cylinder with a pull tab or flat lid. Its constant width makes any point along the body suitable; choose the middle and align the jaws across the can's long axis."
    - "The object is a metal can. It is round, rigid and fairly heavy when full. Approach from above and close the gripper across its width, keeping the fingers away from the sharp edge of the opening if the lid has been removed."
  lid:
    - "The object is a lid: a flat or slightly domed disc, often with a raised knob or a rim around its edge. Grasp it by the knob if it has one, closing the fingers across the knob, or otherwise pinch the outer rim."
    - "Lids vary in size and material, but most are thin covers with a lip around the edge and sometimes a central handle. The general strategy is to grasp the handle or knob, or otherwise close the fingers across the rim."
    - "This is a lid, a shallow round cover meant to sit on a pot or a container. Because it is wide and flat, avoid spanning it; instead, close the gripper across the central knob or straddle its edge."
    - "A lid has a flat surface with a raised rim or a small handle in the middle. The handle offers a compact grasp point: orient the fingers across its narrow side and close. Without a handle, pinch the lid's edge."
    - "Here is a lid. Small screw caps can be grasped across their full diameter, while larger covers should be held at the edge, with the jaws closing across the lip like a clamp."
    - "The target is a container lid, a thin rigid disc with a rolled or ridged border. Bring the fingers down on both sides of the border and close across it, or use the central knob if there is one."
  pan:
    - "The object is a small pan: a shallow round body with a long straight handle attached to one side. Grasp the handle near where it joins the pan, closing the fingers across the handle so the heavy body stays balanced."
    - "Pans differ in size and coating, but they all combine a wide flat cooking surface with a long handle. The general strategy is to grip the handle close to the body, near the centre of mass, with the fingers closing across its width."
    - "This is a frying pan or saucepan. Its round body is too wide for the gripper, but the handle is a long narrow bar. Lower the gripper over the handle near its base and close across it."
    - "A pan has a flat base, a low rim and a protruding handle. Align the jaws across the handle's long axis and grasp it close to the rim, since grasping the far end would create a large torque from the heavy body."
    - "Here the target is a pan with a long handle. Grip the handle from above, choosing the part nearest the body, and close the fingers across its narrow side. The rim can serve as an alternative grasp if the handle is unreachable."
    - "The object is a cooking pan, a heavy, wide vessel with a side handle. Grasp it by the handle with the fingers across the handle's cross-section, and grip firmly because the weight is concentrated in the body."
  cutting_board:
    - "The object is a cutting board: a flat rectangular or oval slab of wood or plastic. It is wide but thin, so grasp it at an edge, closing the fingers across the board's thickness, or use the handle if it has one."
    - "Cutting boards vary in size and material, but they are all thick, rigid, flat plates. The general strategy is to grasp the edge of the board near the middle of a long side, pinching its thickness between the fingers."
    - "This is a cutting board, a flat slab that is much wider than the gripper opening. Bring the gripper down at an edge and close the fingers across the board's thickness, choosing a point near the middle of the longer side for balance."
    - "A cutting board is a rigid plate, often with a handle or a hanging hole at one end. If a narrow handle is present, grasp it by closing the fingers across the handle; otherwise pinch the edge of the board."
    - "Here is a cutting board. Its flat shape offers no graspable height except its border. Align the jaws across the edge, straddle the board's thickness and close firmly, since wooden boards can be fairly heavy."
    - "The target is a chopping board, a thick flat panel. Grip it along its edge rather than its surface, closing the fingers across the thin dimension, and prefer the handle end if the board has a narrow handle."
  spray_bottle:
    - "The object is a spray bottle: a cylindrical or flattened body topped with a trigger sprayer head. Grasp it around the neck just below the sprayer, closing the fingers across the neck, which is narrow and strong."
    - "Spray bottles vary in colour and size, but they share a tall body, a narrow neck and a trigger nozzle. The general strategy is to grasp the neck below the trigger head, with the fingers closing across it."
    - "This is a spray bottle, a container with a trigger mechanism on its neck. If it lies on its side, close the gripper across the narrow side of the body near its middle; otherwise grip the neck just beneath the trigger."
    - "A spray bottle has a smooth body and a bulky sprayer head that is uneven and heavy. Avoid the trigger itself; instead align the jaws across the neck or the narrow side of the body and grasp firmly."
    - "Here the target is a spray bottle. Its body is often flattened, so close the fingers across the narrow side of the body near the centre of mass, or grasp the neck under the sprayer for a more compact grip."
    - "The object is a trigger spray bottle with a long body and a nozzle head. Position the fingers on both sides of the neck and close across it, keeping clear of the trigger so it is not pressed."
  lotion_bottle:
    - "The object is a lotion bottle: a squeezable plastic container with a flip cap or a pump. Grasp it across the narrow side of the body near its middle, closing the fingers gently so the soft plastic is not squeezed too hard."
    - "Lotion bottles vary in shape, but most are oval or cylindrical plastic containers with a cap. The general strategy is to grasp the body across its narrowest width, near the centre of mass, or to grip the cap."
    - "This is a bottle of lotion, a soft-walled container with a pump or dispensing cap. Align the gripper across the flat, narrow side of the body and close firmly but gently, avoiding the pump head."
    - "A lotion bottle has a smooth elongated body that is often flattened. Grasp across the thin dimension, not the wide one, and place the grasp near the middle of the bottle so it stays balanced."
    - "Here the target is a lotion or shampoo bottle. Its cap is small and compact, and the body is a rounded column. Close the fingers across the body just below the cap, choosing its narrowest section."
    - "The object is a plastic lotion bottle with a tapered body and a closure at one end. Lower the gripper over the body and close across its narrow width near the middle, keeping the closing force moderate."
  carton:
    - "The object is a carton: a rectangular box of coated paperboard, often with a gabled or flat end. Grasp it across its narrower side, closing the fingers across the body, or grip the folded seam of the gable."
    - "Cartons vary in size and printing, but they are all lightweight box-shaped containers with flat walls. The general strategy is to grasp across the narrow side of the carton near its middle, with the fingers pressing on opposite flat faces."
    - "This is a carton, such as a milk or juice container, with a square cross-section and a spout. Close the gripper across the flat sides of the body, choosing the narrow dimension so it fits within the gripper opening."
    - "A carton is a rigid-looking but soft paperboard box. Align the jaws across its short side and grip with moderate force to avoid crushing it, placing the grasp near the centre of the carton."
    - "Here the target is a carton. Its walls are flat and parallel, which gives a stable contact for both fingers. Grasp it across its narrowest width, or pinch the sealed fin along its folded edge."
    - "The object is a paperboard carton with a box-like shape. Orient the fingers across the carton's short axis and close on the flat sides, gripping near the middle for balance."
  box:
    - "The object is a box: a rectangular container with flat faces and straight edges. Grasp it across its narrowest side, closing the fingers on opposite flat faces near the centre of the box."
    - "Boxes vary in size, colour and material, but they share a rectangular shape with parallel faces. The general strategy is to close the fingers across the short dimension of the box, near its middle, so the grasp is stable."
    - "This is a box, a cuboid made of cardboard, plastic or wood. Pick the pair of opposite sides that are closest together, align the jaws across that width and grasp near the centre of mass."
    - "A box has flat walls that give good contact for a parallel gripper. If the box is small, grasp it across its short side; if it is too wide, grip the edge of its lid or of a wall instead."
    - "Here the target is a box with a rectangular outline. Avoid grasping across the long dimension, which may exceed the gripper opening. Instead, close the fingers across the narrow side, centred along the box's length."
    - "The object is a small box. Its flat, parallel faces make it easy to grip: lower the gripper, place the fingers on both sides of its shortest width and close firmly."
  # ---------------------------------------------------------------- kitchen: utensils
  spoon:
    - "The object is a spoon: a long thin handle ending in a shallow oval bowl. Grasp it by the handle, close to the bowl where the centre of mass lies, and close the fingers across the handle's narrow width."
    - "Spoons vary in size and material, but they all have a slender handle and a concave bowl. The general strategy is to grasp the handle near its middle or close to the bowl, with the fingers closing across the handle."
    - "This is a spoon, a small utensil with a flat elongated handle and a rounded scoop. Orient the gripper so that the fingers close across the handle's long axis, and grasp it at the neck where the handle joins the bowl."
    - "A spoon is long and thin, with most of its width at the bowl. Because the handle is flat and narrow, it is easy to grasp from above: align the jaws across the handle and close near the centre of the utensil."
    - "Here is a spoon lying flat. Its handle is a thin strip and its bowl is a shallow oval. Grasp the handle, not the bowl, closing the fingers across the strip close to the point where it widens into the bowl."
    - "The target is a spoon. Whether metal, wood or plastic, it has a straight handle and a scooped end. Position the fingers on both sides of the handle near the middle of the spoon and close across it for a balanced grasp."
  fork:
    - "The object is a fork: a long thin handle ending in a head with several prongs. Grasp it by the handle near the middle, closing the fingers across its narrow width, and avoid grasping the prongs."
    - "Forks vary in material and design, but all have a slender handle and a pronged head. The general strategy is to grasp the handle close to its middle, with the fingers closing across the handle's long axis."
    - "This is a fork, a utensil with a flat handle and a row of tines at one end. Lower the gripper over the handle and close across it, choosing a point between the middle and the neck for balance."
    - "A fork is elongated and thin, with its weight spread fairly evenly along the handle. Align the jaws across the handle rather than along it, and grip near the centre so the fork stays level when lifted."
    - "Here the target is a fork. The pronged head is narrow and uneven, so it is a poor grasp point. Instead, straddle the flat handle with the fingers and close across it near the middle of the utensil."
    - "The object is a dinner fork made of metal or plastic. It consists of a straight handle and a head with tines. Grasp it across the handle, near the centre of mass, keeping the fingers clear of the tines."
  knife:
    - "The object is a knife: a long flat blade attached to a thicker handle. Grasp it only by the handle, closing the fingers across the handle's width, and never grasp the blade, which is sharp and too thin for a secure grip."
    - "Knives differ in size and style, but they all consist of a handle and a sharp blade. The general strategy is to grasp the handle near where it meets the blade, close to the centre of mass, with the fingers closing across the handle."
    - "This is a knife, a cutting tool with an elongated handle and a flat cutting edge. For safety, lower the gripper only over the handle and close across it; the blade must never be placed between the fingers."
    - "A knife has a thick handle and a thin, sharp blade extending from it. Align the jaws across the handle's long axis and grasp the handle firmly near its blade end, keeping the fingers on the handle and well away from the cutting edge."
    - "Here the target is a kitchen or table knife. Its handle is the only safe and stable grasp point, since the blade is thin and sharp. Position the fingers on both sides of the handle and close across its narrow side."
    - "The object is a knife with a straight handle and a pointed blade. Grasp the handle near its middle or close to the blade end, closing the fingers across the handle, and avoid any contact with the blade or its edge."
  spatula:
    - "The object is a spatula: a long handle ending in a wide, flat head. Grasp it by the handle near the head, where the centre of mass lies, and close the fingers across the handle's narrow width."
    - "Spatulas vary in material and head shape, but they all have a long narrow handle and a broad flat end. The general strategy is to grasp the handle rather than the thin head, with the fingers closing across the handle."
    - "This is a spatula, a kitchen tool for flipping or spreading. Its flat head is wide and thin, while the handle is a graspable bar. Align the jaws across the handle and grip it near the middle of the tool."
    - "A spatula is a long, light utensil with a paddle-like end. Lower the gripper over the handle, close to the point where it joins the head, and close the fingers across it for a balanced grasp."
    - "Here is a spatula lying flat. The head offers little thickness to hold, so target the handle: straddle it with the open fingers and close across its width, keeping the grasp near the tool's centre of mass."
    - "The target is a spatula or turner with a straight handle and a broad, flat head. Grasp the handle, not the head, orienting the fingers across the handle's long axis and closing firmly."
  ladle:
    - "The object is a ladle: a long handle ending in a deep, round, cup-shaped bowl. Grasp the handle close to the bowl, near the centre of mass, closing the fingers across the handle's width."
    - "Ladles vary in size and material, but all have a long, often curved handle and a deep scoop. The general strategy is to grasp the handle near the bowl, with the fingers closing across it so the bowl does not swing."
    - "This is a ladle, a serving utensil shaped like a large spoon with a deep bowl. Align the gripper across the handle and grasp it just before the bowl, where the weight is concentrated."
    - "A ladle has a slender handle and a heavy hemispherical bowl at one end. Avoid grasping the far end of the handle, which would create a large torque; instead close the fingers across the handle near the bowl."
    - "Here the target is a ladle. Its handle is a narrow bar and its bowl is a round cup. Prefer closing the fingers across the handle close to the bowl; if the handle is hard to reach, pinch the rim of the bowl instead."
    - "The object is a ladle with a long neck and a scooped end. Place the fingers on both sides of the handle near where it joins the bowl and close across it, keeping the grasp firm and balanced."
  whisk:
    - "The object is a whisk: a straight cylindrical handle with a bulb of looped wires at one end. Grasp it by the handle, closing the fingers across the handle's diameter, and avoid squeezing the flexible wire loops."
    - "Whisks vary in size, but they all combine a solid handle with a balloon of thin wires. The general strategy is to grasp the handle near its middle or close to the wires, with the fingers closing across the handle."
    - "This is a whisk, a kitchen tool with a long handle and an open cage of wire loops. The wires deform easily, so lower the gripper over the handle and close across it near where the wires begin."
    - "A whisk is elongated, with a rigid handle and a wide, light wire head. Align the jaws across the handle's long axis and grip it firmly, leaving the wire head free and undisturbed."
    - "Here the target is a whisk. Its handle is the only rigid part suitable for grasping, since the looped wires bend under pressure. Straddle the handle with the fingers and close across it."
    - "The object is a balloon whisk with a round handle and a tapering bundle of wires. Grasp the handle close to the centre of mass, orienting the fingers across the handle, and close with moderate force."
  tongs:
    - "The object is a pair of tongs: two long arms joined at a hinge or spring at one end. Grasp them near the hinged end, closing the fingers across both arms together so they stay closed and balanced."
    - "Tongs vary in length and material, but they are all long, narrow tools made of two connected arms. The general strategy is to grasp across both arms near the middle or the hinge, with the fingers closing across the tool's width."
    - "This is a pair of kitchen tongs. When closed, the two arms lie side by side and form a long, flat shape. Lower the gripper over the arms near the hinge and close across them, pressing the arms together."
    - "Tongs consist of a pair of springy metal or plastic arms connected at one end. Align the jaws across the tool's long axis and grasp near the centre of mass, which lies between the middle and the hinged end."
    - "Here the target is a pair of tongs. The gripping ends are wide and uneven, while the hinged end is compact and rigid. Grasp the hinged part, closing the fingers across both arms at once."
    - "The object is tongs, a long two-armed utensil. Close the gripper across the arms rather than between them, near the middle of the tool, so the grasp holds both arms firmly together."
  # ---------------------------------------------------------------- tools
  screwdriver:
    - "The object is a screwdriver: a long thin metal shaft with a thicker handle. Grasp it by the handle, never the tip, closing the fingers across the handle's diameter near its middle."
    - "Screwdrivers vary in size and handle colour, but they all have a grippy handle and a narrow steel shaft. The general strategy is to grasp the handle close to where it joins the shaft, near the centre of mass, with the fingers closing across it."
    - "This is a screwdriver, a hand tool with a cylindrical handle and a slim shaft ending in a flat or cross-shaped point. Lower the gripper over the handle and close across it, keeping the fingers away from the shaft and its tip."
    - "A screwdriver is elongated, with most of its mass and thickness in the handle. Align the jaws across the handle's long axis and grip it firmly; the shaft is too thin and slippery, and the tip must not be grasped."
    - "Here the target is a screwdriver. Its handle is thick, ridged and easy to grip, while the shaft is narrow. Position the fingers on both sides of the handle and close across it, near the end closest to the shaft."
    - "The object is a screwdriver with a plastic or rubber handle and a metal shaft. Grasp only the handle, orienting the fingers across it, which keeps the grasp stable and away from the working end of the tool."
  scissors:
    - "The object is a pair of scissors: two blades joined at a pivot, each attached to a finger loop handle. Grasp the scissors by the handles, closing the fingers across both loops together, and never grasp the blades."
    - "Scissors vary in size and handle colour, but they all have a pair of loop handles and sharp blades meeting at a pivot screw. The general strategy is to grasp across the handles near the pivot, with the fingers closing across both handles."
    - "This is a pair of scissors. The handles form rings on one side of the pivot, and the pointed blades extend on the other side. Lower the gripper over the handles and close across them, keeping the fingers clear of the blades."
    - "Scissors are a cutting tool whose handles are thicker and safer to hold than the blades. Align the jaws across the handle section, just behind the pivot, and grip both handles firmly so the scissors stay closed."
    - "Here the target is a pair of scissors lying flat. For a safe and stable grasp, place the fingers on either side of the handles and close across them near the pivot, where the centre of mass lies. Do not grasp the blades."
    - "The object is scissors, with plastic or metal finger loops and long steel blades. Grasp the finger loops or the joint between them and the pivot, closing the fingers across the handles rather than along them."
  pliers:
    - "The object is a pair of pliers: two handles joined at a pivot, with short gripping jaws at one end. Grasp the pliers across both handles near the pivot, closing the fingers so the handles are pressed together."
    - "Pliers vary in size and jaw shape, but they all have long handles, a central pivot and a pair of jaws. The general strategy is to grasp the handles close to the pivot, where the tool is heaviest, with the fingers closing across both handles."
    - "This is a pair of pliers, a heavy metal tool with insulated handles. Lower the gripper over the handles just behind the joint and close across them, which keeps the grasp near the centre of mass."
    - "Pliers have a compact metal head and a pair of diverging handles. Align the jaws across the tool's long axis and grasp the handles where they are closest together, so both handles fit between the fingers."
    - "Here the target is a pair of pliers. The head is short and dense, while the handles spread apart. Grip the handles near the pivot, closing across them, or grasp across the head if the handles are too far apart."
    - "The object is pliers, a hinged gripping tool. Position the fingers on both sides of the handles close to the pivot and close across them, gripping firmly because the metal head makes the tool heavy."
  wrench:
    - "The object is a wrench: a long flat metal handle with an open or ring-shaped head at one or both ends. Grasp it by the handle near its middle, closing the fingers across the handle's narrow width."
    - "Wrenches vary in size and head type, but they all have a straight, flat shank and a jaw or ring head. The general strategy is to grasp the shank near the centre of mass, with the fingers closing across it."
    - "This is a wrench, a heavy steel tool shaped like a long bar with shaped ends. Lower the gripper over the middle of the bar and close across it, avoiding the bulky heads at the ends."
    - "A wrench is elongated and dense, with its weight spread along the handle and the head. Align the jaws across the handle rather than along it, and grasp slightly toward the head end for balance."
    - "Here the target is a wrench. Its handle is flat and narrow, making it ideal for a parallel gripper. Straddle the handle with the fingers and close across it near the middle of the tool."
    - "The object is a spanner or adjustable wrench with a solid handle and a jaw head. Grip the handle close to the head, where the centre of mass lies, orienting the fingers across the handle."
  hammer:
    - "The object is a hammer: a long handle with a heavy metal head fixed at one end. Grasp the handle close to the head, near the centre of mass, closing the fingers across the handle's width."
    - "Hammers vary in size and handle material, but they all combine a straight handle with a dense head. The general strategy is to grasp the handle near the head, where the weight is concentrated, with the fingers closing across it."
    - "This is a hammer, a striking tool whose head is much heavier than its handle. Grasping the far end of the handle would let the head swing down, so lower the gripper over the handle just below the head and close across it."
    - "A hammer has a wooden, fibreglass or steel handle and a metal head with a face and a claw. Align the jaws across the handle's long axis and grasp it close to the head so the tool stays balanced when lifted."
    - "Here the target is a hammer. The head is bulky and irregular, while the handle is a smooth bar. Grip the handle near its junction with the head, closing the fingers across the handle."
    - "The object is a hammer with a long shaft and a heavy head. Position the fingers on both sides of the shaft, close to the head, and close across it firmly to support the weight."
  brush:
    - "The object is a brush: a handle attached to a head covered with bristles. Grasp it by the handle, closing the fingers across the handle's narrow width, and avoid grasping the soft bristles."
    - "Brushes vary in size and purpose, from hairbrushes to cleaning brushes, but they all have a handle and a bristled head. The general strategy is to grasp the handle near its middle or close to the head, with the fingers closing across it."
    - "This is a brush, an elongated tool with a flat or round head full of bristles. Lower the gripper over the handle and close across it near the head, where the centre of mass usually lies."
    - "A brush has a rigid body and a bristle head that deforms under pressure. Align the jaws across the handle, not the bristles, and grip firmly for a stable lift."
    - "Here the target is a brush. Its handle is a solid bar, and its head is wider and covered with bristles. Grip the handle, orienting the fingers across its short side and closing near its middle."
    - "The object is a brush with a long handle and a bristled end. Position the fingers on both sides of the handle close to the head and close across it; if the brush has no handle, grasp across the narrow sides of its back."
  paintbrush:
    - "The object is a paintbrush: a slender handle, a metal ferrule and a tuft of bristles. Grasp it across the handle or the ferrule, closing the fingers across its narrow width, and avoid the bristles."
    - "Paintbrushes vary in width and length, but they all have a long thin handle ending in a bristle head. The general strategy is to grasp the handle near the ferrule, close to the centre of mass, with the fingers closing across it."
    - "This is a paintbrush, a light tool shaped like a thin rod with bristles at one end. Lower the gripper over the handle and close across it, keeping the bristles free and away from the fingers."
    - "A paintbrush has a flat or round wooden handle and a metal band holding the bristles. Align the jaws across the handle or the metal band and grip gently but firmly."
    - "Here the target is a paintbrush. The bristles are soft and deformable, so they are not a stable grasp point. Instead, straddle the handle with the fingers and close across it near its middle."
    - "The object is a paintbrush with a long handle and a bristle head. Grasp the handle close to the metal ferrule, orienting the fingers across the handle's axis so the brush stays balanced."
  comb:
    - "The object is a comb: a thin, flat strip with a solid spine and a row of teeth, sometimes with a handle. Grasp it by the handle or across the comb's narrow width near its middle, closing the fingers on the spine and the teeth."
    - "Combs vary in length and tooth spacing, but they are all flat, thin and elongated. The general strategy is to grasp across the comb's short dimension near its centre, or to grip the handle if it has one."
    - "This is a comb, a light plastic or wooden strip with fine teeth. Lower the gripper near the middle of the comb and close across its width, so that one finger presses on the solid spine."
    - "A comb is long and narrow, with a rigid back and flexible teeth. Align the jaws across the comb's long axis and grasp the solid part, preferring the handle when present."
    - "Here the target is a comb. Its handle, if present, is the thickest part and the easiest to grasp. Close the fingers across the handle; otherwise straddle the comb's width near the centre."
    - "The object is a comb lying flat. Since it is very thin, the best grasp closes across its short side, near the middle of its length, with the fingers placed on the spine and on the row of teeth."
  tape:
    - "The object is a roll of tape: a ring of wound tape around a hollow cardboard core. Grasp it by the ring wall, placing one finger inside the hole and one outside, or close across the whole roll if it is small enough."
    - "Tape rolls vary in width and colour, but they are all short, hollow cylinders. The general strategy is to grasp the wall of the ring, with the fingers closing across the wound tape, or to span the full roll if it fits."
    - "This is a roll of tape lying flat, shaped like a thick ring with a central hole. Lower the gripper so that one finger enters the hole, then close across the ring's wall for a firm grasp."
    - "A tape roll is a ring with a large central hole and a solid wound wall. Align the jaws across the wall at any point on the ring and pinch it, which is secure because the wall is rigid."
    - "Here the target is a roll of adhesive tape. Its round outer surface is smooth and its inner core is stiff. Grasp across the narrow wall of the ring, or, for a small roll, close across its outer diameter."
    - "The object is a tape roll or a tape dispenser. If it is a bare roll, pinch its ring wall between the fingers; if it sits in a dispenser, grasp across the narrow side of the dispenser body."
  stapler:
    - "The object is a stapler: an elongated body with a hinged arm over a base. Grasp it across its narrow width near the middle, closing the fingers on both sides of the body so the arm and base are held together."
    - "Staplers vary in size and colour, but they all have a long, narrow, hinged body. The general strategy is to grasp across the short side of the stapler near its centre of mass, with the fingers pressing on the sides."
    - "This is a stapler, a compact office tool shaped like a long block. Lower the gripper over its middle and close across its width, which is narrow enough for the gripper and gives flat contact surfaces."
    - "A stapler has a heavy metal base and an upper arm joined to it by a hinge at one end. Align the jaws across the stapler's long axis and grasp near the middle, where both parts can be held firmly together."
    - "Here the target is a stapler. Its sides are flat and parallel, making it easy to hold. Place the fingers on both sides of the body near the middle or the hinge end and close across it."
    - "The object is a desk stapler, an elongated, rigid tool. Grip it across its narrow side, not along its length, and choose a point close to its centre for a balanced lift."
  # ---------------------------------------------------------------- office and stationery
  marker:
    - "The object is a marker: a thick cylindrical pen with a cap at one end. Grasp it across its body near the middle, closing the fingers across the barrel's diameter, perpendicular to its long axis."
    - "Markers vary in colour and thickness, but they are all short rigid cylinders with a cap. The general strategy is to grasp the barrel near the centre of mass, with the fingers closing across its width."
    - "This is a marker, an elongated object with a round or oval cross-section. Lower the gripper over the middle of the barrel and close across it, so the marker does not rotate or slip."
    - "A marker has a smooth barrel and a removable cap that adds some width at one end. Align the jaws across the marker's long axis and grip the barrel near its middle."
    - "Here the target is a marker. Its thin cylindrical shape is easy to grasp from above: straddle the barrel with the fingers and close across it, choosing a point halfway along its length."
    - "The object is a felt marker with a plastic barrel and cap. Grip it across the barrel, not along it, close to the centre, with moderate force since the barrel may be hollow."
  pen:
    - "The object is a pen: a thin cylindrical barrel with a cap or clicker at one end. Grasp it across the barrel near its middle, closing the fingers across the pen's narrow diameter."
    - "Pens vary in colour and design, but they are all long, slim cylinders. The general strategy is to grasp the barrel near the centre of mass, with the fingers closing across it, perpendicular to the pen's length."
    - "This is a pen, a small writing tool with a round barrel and sometimes a pocket clip. Lower the gripper over the middle of the barrel and close across it, keeping the grasp centred so the pen stays balanced."
    - "A pen is very thin and light, which makes it easy to roll. Align the jaws across its long axis and close firmly near its middle, so that both fingers contact the barrel."
    - "Here the target is a pen. Its barrel is narrow and uniform along most of its length. Place the fingers on both sides of the barrel, near the centre, and close across it."
    - "The object is a ballpoint pen with a smooth barrel. Grasp the barrel across its width at the middle, not along its length, so the pen is held level and cannot roll away."
  pencil:
    - "The object is a pencil: a long, thin wooden rod with a hexagonal or round cross-section, often with an eraser at one end. Grasp it across the body near its middle, closing the fingers across its narrow diameter."
    - "Pencils vary in colour and length, but they are all slim rods with a sharpened writing end. The general strategy is to grasp the body near the centre of mass, with the fingers closing across it."
    - "This is a pencil, a light, rigid stick of wood with a graphite core. Lower the gripper over the middle of the pencil and close across it, perpendicular to its long axis."
    - "A pencil is elongated and thin, and its flat faces help prevent rolling. Align the jaws across the pencil and grip it halfway along its length for a balanced grasp."
    - "Here the target is a pencil. Its sharpened end is narrow and pointed, so it is not a good grasp point. Straddle the middle of the body with the fingers and close across it."
    - "The object is a pencil with a painted body and a metal band holding an eraser. Grasp the body across its width near the centre, keeping the fingers away from the sharpened end."
  eraser:
    - "The object is an eraser: a small rectangular block of soft rubber. Grasp it across its narrow side near its middle, closing the fingers on opposite flat faces with moderate force."
    - "Erasers vary in colour and size, but they are all small, soft, box-shaped blocks. The general strategy is to grasp across the short dimension of the eraser, with the fingers pressing its opposite sides."
    - "This is an eraser, a compact rubber block with flat faces. Lower the gripper over its centre and close across its width, which easily fits within the gripper opening."
    - "An eraser is light and slightly deformable. Align the jaws across the eraser's short axis and close with moderate force, placing the fingers at the middle of its long sides."
    - "Here the target is an eraser. Its flat parallel sides give a secure contact for both fingers. Grip it across its narrowest width, centred along its length, and lift it gently."
    - "The object is a rubber eraser, possibly in a cardboard sleeve. Grasp across the block's short side near its centre, orienting the fingers square to its long edges."
  ruler:
    - "The object is a ruler: a long, flat, thin strip of plastic, wood or metal with straight edges. Grasp it across its narrow width near its middle, closing the fingers on its long edges."
    - "Rulers vary in length and material, but they are all rigid, flat and narrow. The general strategy is to grasp across the short dimension of the ruler, halfway along its length, so it stays level when lifted."
    - "This is a ruler, a straight measuring strip lying flat. Lower the gripper over its centre and close across its width, with the fingers pressing on its parallel long edges."
    - "A ruler is long and thin, and its weight is distributed evenly along its length. Align the jaws across the ruler's long axis and grasp it at the middle, where the centre of mass lies."
    - "Here the target is a ruler. Its edges are straight and parallel, which makes a stable grasp easy. Straddle the ruler with the fingers near its midpoint and close across it."
    - "The object is a straight ruler. Grip it across its width rather than along its length, close to the centre, so that it does not swing or bend during the lift."
  book:
    - "The object is a book: a rectangular block of pages bound along a spine, with hard or soft covers. It is usually too wide to span, so grasp it by the spine or an edge, closing the fingers across the book's thickness."
    - "Books vary in size and thickness, but they are all flat, rectangular and fairly heavy. The general strategy is to grasp the spine or a long edge, with the fingers pinching the book across its thickness near the middle of that edge."
    - "This is a book lying flat. Its covers are wide, but its thickness fits within the gripper. Lower the gripper over the spine and close across it, gripping the whole block of pages."
    - "A book has a stiff spine along one edge and loose page edges along the others. Align the jaws across the spine near its midpoint and grip firmly, so the pages do not fan open."
    - "Here the target is a book. A small paperback can be grasped across its narrow width, but a large book should be gripped at the spine, with the fingers closing across its thickness."
    - "The object is a hardcover or paperback book. Grip it by its spine or edge, orienting the fingers across the book's thickness, and close firmly because books are heavy."
  notebook:
    - "The object is a notebook: a thin, flat stack of paper with a soft or stiff cover, often spiral-bound. Grasp it by an edge, preferably the binding, closing the fingers across its thickness."
    - "Notebooks vary in size and binding, but they are all wide, thin and flexible. The general strategy is to grasp the spine or spiral binding, with the fingers closing across it near the middle of its length."
    - "This is a notebook lying flat. It is too wide to span, but its bound edge is stiff and thick enough to pinch. Lower the gripper over the binding and close across it."
    - "A notebook has a flexible cover and pages that can bend. Align the jaws across the bound edge at its midpoint and grip firmly, so the notebook does not sag when lifted."
    - "Here the target is a spiral notebook or pad. Its wire coil is rigid and offers a good grasp; place the fingers on both sides of the coil and close across it."
    - "The object is a notebook or notepad. Grip it by its spine or a long edge, orienting the fingers across the notebook's thickness, near the centre of that edge."
  # ---------------------------------------------------------------- household hardware
  flashlight:
    - "The object is a flashlight: a cylindrical body with a wider head containing the lamp and lens. Grasp it across the body near its middle, closing the fingers across the barrel's diameter."
    - "Flashlights vary in size, but they all have a tubular battery body and a wider lens head. The general strategy is to grasp the body near the centre of mass, with the fingers closing across it."
    - "This is a flashlight, a hand torch with a long barrel and a flared head. Lower the gripper over the barrel and close across it, avoiding the wider head, which may exceed the gripper opening."
    - "A flashlight is an elongated cylinder that may roll. Align the jaws across its long axis and grasp the barrel firmly near its middle, where the batteries make it heaviest."
    - "Here the target is a flashlight. Its barrel is narrow and uniform, while its head is wider. Place the fingers on both sides of the barrel and close across it, away from the lens."
    - "The object is a torch with a round body and a lens head. Grip it across the body, close to the centre of its length, so it remains balanced when lifted."
  lock:
    - "The object is a padlock: a heavy rectangular body with a curved metal shackle. Grasp it across the narrow side of the body, closing the fingers on its flat faces, or close across the shackle bar."
    - "Locks vary in size and material, but a padlock always has a dense body and a U-shaped shackle. The general strategy is to grasp the body across its thinnest dimension, near the centre of mass."
    - "This is a lock, a compact and heavy metal object. Lower the gripper over the body and close across its narrow width, which gives flat, parallel contact surfaces."
    - "A padlock has a solid block body and a looped shackle. Align the jaws across the body rather than the shackle, since the body holds most of the weight, and grip firmly."
    - "Here the target is a padlock. Its shackle is a thin round bar and its body is a flat block. Grasp across the block's narrow side, or across the shackle bar if the body is hard to reach."
    - "The object is a small lock with a keyhole body and a metal loop. Position the fingers on both sides of the body and close across it, keeping the grasp close to the centre."
  key:
    - "The object is a key: a small, flat metal piece with a wide head, called the bow, and a narrow toothed shank. Grasp it by the bow, closing the fingers across its width, which gives the largest contact area."
    - "Keys vary in shape and size, but they all have a broad head and a thin notched shank. The general strategy is to grasp the head of the key, with the fingers closing across its width."
    - "This is a key, a tiny and thin object lying flat. Lower the gripper carefully over the key's head and close across it, since the narrow notched part offers little to hold."
    - "A key is flat and light, with most of its width in the head. Align the jaws across the key's long axis at the head, and close precisely so both fingers contact its edges."
    - "Here the target is a key, possibly with a key ring. The ring is a thin loop, while the head is a flat plate. Grasp across the head of the key, or across a thick part of the ring."
    - "The object is a metal key. Grip its rounded head across its width rather than along its length, keeping the fingers away from the notched shank."
  candle:
    - "The object is a candle: a solid cylinder of wax with a wick at one end. Grasp it across its body near the middle, closing the fingers across its diameter, and do not grasp the thin wick."
    - "Candles vary in size and colour, but most are smooth wax cylinders or tapers. The general strategy is to grasp across the candle's body near its centre of mass, with the fingers closing across its width."
    - "This is a candle, which may stand upright or lie on its side. Lower the gripper over its body and close across it, perpendicular to its long axis, with moderate force to avoid denting the wax."
    - "A candle is rigid but soft-surfaced, and tapered candles narrow toward the wick. Align the jaws across the thickest, most stable section near the middle and grip gently."
    - "Here the target is a candle, possibly in a glass holder. For a bare candle, straddle its body and close across it; for a jar candle, grasp the rim of the glass."
    - "The object is a wax candle. Grip it across its width, not along its length, near the centre of the candle, keeping the fingers away from the wick."
  stick:
    - "The object is a stick: a long, thin, rigid rod of wood or plastic. Grasp it across its body near the middle, closing the fingers across its narrow diameter, where the centre of mass lies."
    - "Sticks vary in length and thickness, but they are all elongated, narrow objects. The general strategy is to grasp across the stick at its midpoint, with the fingers closing perpendicular to its length."
    - "This is a stick, a slender rod that may be slightly bent or knotted. Lower the gripper over its centre and close across it, so the stick stays balanced when lifted."
    - "A stick is light and uniform, and its weight is spread evenly. Align the jaws across the stick's long axis halfway along its length and grip firmly."
    - "Here the target is a stick or dowel. Grasping an end would make it swing, so place the fingers on both sides of the middle and close across it."
    - "The object is a wooden stick. Grip it across its width rather than along its length, close to the centre, choosing a straight section for good contact."
  # ---------------------------------------------------------------- electronics
  remote:
    - "The object is a remote control: a long, narrow, box-shaped body with buttons on its face. Grasp it across its narrow width near the middle, closing the fingers on its long sides."
    - "Remotes vary in size and colour, but they are all elongated, flat, rectangular devices. The general strategy is to grasp across the short dimension near the centre of mass, with the fingers pressing on the sides."
    - "This is a remote control, a handheld device with a rounded rectangular shape. Lower the gripper over its middle and close across its width, which fits easily within the gripper opening."
    - "A remote has a battery compartment that makes one end slightly heavier. Align the jaws across the remote's long axis and grasp it near its middle or slightly toward the battery end."
    - "Here the target is a remote control. Its flat, parallel sides give good contact for both fingers. Straddle the body with the fingers and close across its narrow side."
    - "The object is a television remote, a slim rectangular block. Grip it across its width rather than along its length, close to the centre, so it stays level when lifted."
  phone:
    - "The object is a phone: a flat rectangular slab with rounded corners. Grasp it across its short side near the middle, closing the fingers on its long edges rather than on the screen."
    - "Phones vary in size and colour, but modern ones are thin, rigid slabs with a screen on one face. The general strategy is to grasp across the narrow width near the centre of mass, with the fingers on the long edges."
    - "This is a mobile phone, a flat device with a glass screen. Lower the gripper over its middle and close across its width, gripping the edges rather than pressing on the screen."
    - "A phone is thin and its edges are smooth, so the grasp must be precise. Align the jaws across the phone's long axis and close on its sides, halfway along its length."
    - "Here the target is a phone, possibly in a case. Its width usually fits within the gripper opening. Straddle the phone with the fingers and close across its short side near the middle."
    - "The object is a smartphone or older handset with a compact rectangular body. Grip it across its narrowest width, centred along its length, so it stays level when lifted."
  mouse:
    - "The object is a computer mouse: a small rounded body with buttons at its front and sometimes a cable. Grasp it across its width near the middle, closing the fingers on its sides."
    - "Mice vary in shape and colour, but they are all compact, dome-shaped devices that fit in a hand. The general strategy is to grasp across the narrow width of the body, with the fingers pressing on its sides."
    - "This is a mouse, an oval, slightly domed device. Lower the gripper over its centre and close across its width, which fits easily within the gripper opening."
    - "A mouse has a smooth curved shell that can be slippery. Align the jaws across the mouse's long axis and grip its sides firmly near the middle, where the body is most stable."
    - "Here the target is a mouse. Its cable, if present, is thin and flexible and should not be grasped. Place the fingers on both sides of the body and close across it."
    - "The object is a computer mouse with a rounded shell. Grip it across its sides, not along its length, near the centre of the body, so it stays balanced."
  headphones:
    - "The object is a pair of headphones: a curved headband with an ear cup at each end. Grasp them by the headband, closing the fingers across the band near its middle."
    - "Headphones vary in size and style, but over-ear models all have an arched band connecting a pair of padded ear cups. The general strategy is to grasp the headband, with the fingers closing across its narrow width."
    - "This is a pair of headphones. The headband is a thin, rigid arc, while the ear cups are bulky and soft. Lower the gripper over the band and close across it, or grasp across a single ear cup."
    - "Headphones have a curved band and a pair of cushioned cups. Align the jaws across the headband near its centre, where the weight of both cups is balanced, and close firmly."
    - "Here the target is a pair of headphones. The cushions deform easily, so the headband is the best grasp point. Straddle the band with the fingers and close across it."
    - "The object is a headset with a band and ear cups, possibly with a cable. Grip the headband across its width near the middle, avoiding the cable and the soft pads."
  cable:
    - "The object is a cable: a long, thin, flexible cord with a plug or connector at one or both ends. Grasp it by the plug or another thick, rigid part, closing the fingers across the plug's narrow width."
    - "Cables vary in length and colour, but they are all flexible cords with rigid connectors. The general strategy is to grasp a plug or a thick coiled section, with the fingers closing across it, since the thin cord alone is hard to hold."
    - "This is a cable, which may be coiled or loose. Lower the gripper over the connector or over a bundle of coiled cord and close across it, so the grasp holds a rigid or thick part."
    - "A cable is flexible and deforms when lifted, so its plug is the most reliable grasp point. Align the jaws across the plug body and grip firmly, rather than pinching the thin wire."
    - "Here the target is a cable or cord. If it is coiled, grasp across the thickest part of the coil; otherwise grip the connector, closing the fingers across its flat sides."
    - "The object is an electrical cable with a plug. Grip the plug housing across its width, or grasp a thick, bundled part of the cord, orienting the fingers across it."
  battery:
    - "The object is a battery: a small rigid cylinder with a flat end and a raised terminal at the other end. Grasp it across its body near the middle, closing the fingers across its diameter."
    - "Batteries vary in size, but common ones are short metal cylinders or small rectangular blocks. The general strategy is to grasp across the body near the centre, with the fingers closing across its narrow width."
    - "This is a battery, a compact, dense cell with a smooth metal casing. Lower the gripper over its middle and close across it, perpendicular to its long axis, so it cannot roll away."
    - "A battery is small, heavy for its size and slippery. Align the jaws across the battery's length and grip it firmly at its midpoint, where both fingers contact the curved wall."
    - "Here the target is a battery. Its uniform cylindrical or box shape makes any point along the body suitable. Straddle the middle of the battery with the fingers and close across it."
    - "The object is a battery cell. Grip it across its width rather than along its length, close to the centre, with precise finger placement because the object is small."
  light_bulb:
    - "The object is a light bulb: a rounded glass globe attached to a narrow metal screw base. Grasp it gently around the base or neck, closing the fingers across it, and avoid squeezing the fragile glass."
    - "Light bulbs vary in shape and size, but they all have a delicate glass or plastic bulb and a metal base. The general strategy is to grasp the base or the narrow neck just above it, with the fingers closing gently across it."
    - "This is a light bulb, a fragile object that is widest at the globe and narrowest at the screw base. Lower the gripper over the base and close across it with low force, keeping the fingers off the glass."
    - "A light bulb has a pear-shaped glass envelope and a threaded metal cap. Align the jaws across the metal cap or the neck and grip gently, since the glass can break under pressure."
    - "Here the target is a light bulb lying on its side. Its base is a short, rigid cylinder that is easy to hold. Place the fingers on both sides of the base and close across it gently."
    - "The object is a bulb with a glass globe and a screw base. Grip it around the neck where the glass meets the metal, orienting the fingers across the bulb's axis and using only light force."
  game_controller:
    - "The object is a game controller: a curved body with a grip handle on each side and buttons in the middle. Grasp it across one of the handles, closing the fingers across the handle's width, or across the central body."
    - "Game controllers vary in design, but most have a wide central body and a pair of protruding grips. The general strategy is to grasp a grip or the short dimension of the central body, with the fingers closing across it."
    - "This is a game controller, a handheld device with rounded handles. Lower the gripper over a handle and close across it, or straddle the middle of the body across its shortest dimension."
    - "A game controller is wide and irregular, with buttons and thumbsticks on its face. Align the jaws across the short dimension of the central body, near the centre of mass, and grip its opposite edges."
    - "Here the target is a game controller. Its handles are shaped to be held and give a firm grasp. Place the fingers on both sides of a handle and close across it."
    - "The object is a gamepad with a central body and side grips. Grip it across its narrow depth near the middle, rather than across its full width, so the gripper can close fully."
  # ---------------------------------------------------------------- fruit and vegetables
  apple:
    - "The object is an apple: a roughly spherical fruit with a small stem and a slight dimple at each end. Grasp it across its narrowest width near the middle, closing the fingers on opposite sides of the fruit."
    - "Apples vary in colour and size, but they are all round, firm fruits that fit within the gripper. The general strategy is to grasp across the apple's narrowest width through its centre, so the fingers press on opposite sides."
    - "This is an apple, a smooth round fruit. Lower the gripper so the fingers straddle the fruit and close across its middle, through the centre, gripping firmly but not enough to bruise it."
    - "An apple has a firm skin and a near-spherical shape that can roll. Align the jaws across the fruit's centre, choosing its narrowest direction, and close with moderate force."
    - "Here the target is an apple. Its stem is too small and weak to hold, so grasp the body of the fruit instead, placing the fingers on both sides of its middle and closing across it."
    - "The object is an apple with a round body and a short stem. Grip it across its narrowest width, through the middle of the fruit, so the grasp is centred and stable."
  banana:
    - "The object is a banana: a long, curved fruit with a thick peel and a stem at one end. Grasp it across its narrow width near the middle of the curve, closing the fingers on opposite sides of the peel."
    - "Bananas vary in ripeness and size, but they are all elongated, curved and fairly soft. The general strategy is to grasp across the banana's narrow width near its centre of mass, with gentle finger pressure."
    - "This is a banana, a crescent-shaped fruit with a rounded cross-section. Lower the gripper over the middle of the banana and close across it, perpendicular to its curved length."
    - "A banana is long and bent, with its centre of mass near the middle of the curve. Align the jaws across the fruit at that point and grip gently, since ripe bananas bruise easily."
    - "Here the target is a banana. Its stem end is narrow and firm, but grasping there would unbalance it. Place the fingers on both sides of the middle of the fruit and close across it."
    - "The object is a banana with a yellow or green peel. Grip it across its width rather than along its length, close to the middle, using moderate force so the soft fruit is not crushed."
  orange:
    - "The object is an orange: a round citrus fruit with a thick, dimpled peel. Grasp it across its narrowest width near the middle, closing the fingers on opposite sides of the fruit."
    - "Oranges vary in size and colour, but they are all near-spherical fruits with a textured skin. The general strategy is to grasp across the fruit through its centre, with the fingers pressing on opposite sides."
    - "This is an orange, a ball-shaped fruit with a firm peel. Lower the gripper so the fingers straddle the fruit and close across its middle, gripping firmly enough to hold it without squeezing."
    - "An orange is round and can roll easily. Align the jaws across the fruit's centre and close quickly and evenly, so both fingers make contact with the peel at the same moment."
    - "Here the target is an orange. Its slightly flattened shape means its width is not the same in every direction; grasp across the narrower width near the middle, closing the fingers on the peel."
    - "The object is an orange, a citrus fruit with a rough surface that gives good friction. Grip it across its middle, keeping the grasp centred on the fruit and the force moderate."
  lemon:
    - "The object is a lemon: an oval citrus fruit with a pointed end at each pole and a textured peel. Grasp it across its narrowest width near the middle, closing the fingers on opposite sides of the fruit."
    - "Lemons vary in size and shade, but they are all small, egg-shaped fruits. The general strategy is to grasp across the lemon's short axis through its centre, so the grasp is centred on the fruit."
    - "This is a lemon, an elongated oval fruit with a firm rind. Lower the gripper over its middle and close across it, perpendicular to its long axis, with moderate force."
    - "A lemon is shaped like a small rugby ball and can roll. Align the jaws across the fruit's long axis and grip it at the middle, pressing on the widest part of its oval body."
    - "Here the target is a lemon. Its pointed ends are narrow but unstable to hold, so place the fingers on both sides of its middle and close across the fruit."
    - "The object is a lemon with a bright, bumpy peel. Grip it across its narrow width halfway along its length, keeping the grasp centred and gentle."
  pear:
    - "The object is a pear: a fruit with a wide rounded body that narrows into a neck and a stem. Grasp it across its narrowest width near the middle of the body, closing the fingers on opposite sides."
    - "Pears vary in colour and size, but they all have a bulbous body and a tapered neck. The general strategy is to grasp across the fruit near its middle, with the fingers closing across its short axis."
    - "This is a pear, a teardrop-shaped fruit with a short stem. Lower the gripper over the middle of the body and close across it, perpendicular to the fruit's axis, since the thin neck would not hold its weight well."
    - "A pear has a soft skin that bruises easily and an uneven shape. Align the jaws across the fruit's long axis near its centre of mass, which lies in the round body, and close gently."
    - "Here the target is a pear. Its stem is small and weak, so grasp the body instead, placing the fingers on both sides of the fruit near its middle and closing across it."
    - "The object is a pear with a smooth skin and a tapered shape. Grip it across its narrow width near the middle, with moderate force, keeping the grasp centred on its axis."
  tomato:
    - "The object is a tomato: a round, soft fruit with a smooth, shiny skin and a small green stem. Grasp it gently across its narrowest width near the middle, closing the fingers on opposite sides."
    - "Tomatoes vary in size and colour, but they are all round, slightly flattened and easily squashed. The general strategy is to grasp across the fruit through its centre, with low closing force."
    - "This is a tomato, a soft sphere with a delicate skin. Lower the gripper so the fingers straddle the fruit and close across its middle, stopping as soon as both fingers make contact."
    - "A tomato is juicy and deformable, so excessive pressure would crush it. Align the jaws across the fruit's narrowest dimension near its middle and grip gently."
    - "Here the target is a tomato. Its stem and leaves are too small to hold, so place the fingers on both sides of the body and close across it gently."
    - "The object is a tomato with a round, glossy body. Grip it across its width, centred on the fruit, using light force to avoid bursting the skin."
  potato:
    - "The object is a potato: an irregular, oval tuber with a rough, earthy skin. Grasp it across its narrowest width near the middle, closing the fingers on opposite sides of the tuber."
    - "Potatoes vary in size and shape, but most are lumpy ovals that are firm and heavy. The general strategy is to grasp across the short axis of the potato near its centre of mass."
    - "This is a potato, a solid, elongated vegetable. Lower the gripper over its middle and close across it, perpendicular to its long axis, gripping firmly since it is dense and rigid."
    - "A potato has an uneven surface with small bumps and eyes. Align the jaws across the tuber's narrowest width, near the centre, so the fingers contact its flatter sides."
    - "Here the target is a potato. Because it is oval, grasping along its length would require a wide opening; instead straddle its narrow side near the middle and close across it."
    - "The object is a potato with a brown or red skin. Grip it across its width at the middle, keeping the grasp centred so the tuber does not rotate."
  onion:
    - "The object is an onion: a round bulb with a papery skin, a dry root end and a pointed neck. Grasp it across its narrowest width near the middle, closing the fingers on opposite sides of the bulb."
    - "Onions vary in size and colour, but they are all round or slightly flattened bulbs. The general strategy is to grasp across the onion through its centre, with the fingers pressing on opposite sides."
    - "This is an onion, a spherical vegetable with thin, flaky outer layers. Lower the gripper over its middle and close across it firmly, since the loose skin may slip."
    - "An onion has a firm, layered body and a tapered neck. Align the jaws across the bulb's narrowest dimension near its centre and close with moderate force."
    - "Here the target is an onion. Its neck is dry and weak, so grasp the bulb itself, placing the fingers on both sides of its middle and closing across it."
    - "The object is a brown, red or white onion. Grip it across its width through the middle of the bulb, keeping the grasp centred on the vegetable."
  carrot:
    - "The object is a carrot: a long, tapered root that is thick at the crown and thin at the other end. Grasp it across its body near the middle or slightly toward the thick end, closing the fingers across its diameter."
    - "Carrots vary in length and thickness, but they are all cone-shaped roots. The general strategy is to grasp across the carrot near its centre of mass, which lies toward the thicker end, with the fingers closing across it."
    - "This is a carrot, an elongated orange vegetable that narrows along its length. Lower the gripper over its thicker half and close across it, perpendicular to its long axis."
    - "A carrot is rigid and slightly rough, with its weight concentrated at the wide end. Align the jaws across the root near the middle of its thick section and grip firmly."
    - "Here the target is a carrot. Its thin end is too narrow and light to balance the rest, so place the fingers on both sides of the body near its middle and close across it."
    - "The object is a carrot, possibly with leafy greens attached. Grip the root across its width, close to the centre of mass, rather than grasping the leaves."
  garlic:
    - "The object is a head of garlic: a small, round bulb made of clustered cloves wrapped in papery skin. Grasp it across its narrowest width near the middle, closing the fingers on opposite sides of the bulb."
    - "Garlic bulbs vary in size, but they are all small, rounded and slightly flattened, with a pointed neck. The general strategy is to grasp across the bulb through its centre, with moderate finger pressure."
    - "This is a garlic bulb, a compact, lumpy sphere. Lower the gripper over its middle and close across it, so both fingers press on the clustered cloves rather than the dry neck."
    - "A head of garlic is light and irregular, with a flat root end. Align the jaws across the bulb's narrowest dimension near its centre and grip gently but securely."
    - "Here the target is garlic. Its papery skin can slide, so place the fingers on both sides of the bulb, centred on its middle, and close across it firmly enough to hold."
    - "The object is a garlic head, a white bulb of cloves. Grip it across its width through the middle, keeping the fingers away from the thin, dry neck."
  bell_pepper:
    - "The object is a bell pepper: a hollow, lobed vegetable with a thick stem at one end. Grasp it across its narrowest width near the middle, closing the fingers on opposite sides of the pepper."
    - "Bell peppers vary in colour and size, but they are all boxy, rounded and hollow inside. The general strategy is to grasp across the pepper through its centre, or to close across the thick stem if the body is too wide."
    - "This is a bell pepper, a light, glossy vegetable with a waxy skin. Lower the gripper over its middle and close across it with moderate force, since the walls can crack."
    - "A bell pepper has an uneven, lobed outline and a sturdy stem. Align the jaws across the pepper's narrowest dimension near its centre, or across the stem, and grip gently."
    - "Here the target is a bell pepper. Its body may be wider than the gripper opening; in that case, grasp the stem by closing the fingers across it, otherwise straddle the body."
    - "The object is a pepper with a rounded, lobed body and a short stem. Grip it across its width through the middle, keeping the grasp centred and gentle."
  cucumber:
    - "The object is a cucumber: a long, cylindrical vegetable with a dark green, slightly bumpy skin. Grasp it across its body near the middle, closing the fingers across its diameter."
    - "Cucumbers vary in length, but they are all elongated cylinders with rounded ends. The general strategy is to grasp across the cucumber near its centre of mass, with the fingers closing across its narrow width."
    - "This is a cucumber, a firm and fairly heavy vegetable. Lower the gripper over its middle and close across it, perpendicular to its long axis, so it stays balanced."
    - "A cucumber is long and uniform in thickness, and its weight is spread along its length. Align the jaws across the vegetable at its midpoint and grip firmly."
    - "Here the target is a cucumber. Its ends are narrow and rounded, so grasping there would make it swing; place the fingers on both sides of the middle and close across it."
    - "The object is a cucumber or zucchini with a smooth or ridged skin. Grip it across its width rather than along its length, close to the centre of the vegetable."
  # ---------------------------------------------------------------- bathroom and personal care
  toothbrush:
    - "The object is a toothbrush: a long, slender handle with a small bristled head at one end. Grasp it by the handle near its middle, closing the fingers across the handle's narrow width."
    - "Toothbrushes vary in colour and design, but they all combine a thin plastic handle with a bristle head. The general strategy is to grasp the handle near the centre of mass, with the fingers closing across it."
    - "This is a toothbrush, a light, elongated object. Lower the gripper over the handle and close across it, keeping the fingers away from the soft bristles."
    - "A toothbrush has a flat or slightly curved handle that is easy to hold. Align the jaws across the handle's long axis and grip it halfway along its length."
    - "Here the target is a toothbrush. The bristle head is small and deformable, so it is a poor grasp point. Straddle the handle with the fingers and close across it."
    - "The object is a manual or electric toothbrush. Grip the handle across its width, not along its length, close to the middle, for a balanced lift."
  toothpaste:
    - "The object is a tube of toothpaste: a soft, flattened tube with a sealed crimped end and a screw cap. Grasp it across its narrow width near the middle, closing the fingers gently on opposite sides."
    - "Toothpaste tubes vary in size, but they are all flexible, elongated tubes that widen toward the crimped end. The general strategy is to grasp across the tube near its centre, or across the cap, with moderate force."
    - "This is a toothpaste tube, a light, squeezable container. Lower the gripper over its middle and close across it, perpendicular to its long axis, without squeezing too hard."
    - "A toothpaste tube has a round cap, a tapering body and a flat sealed end. Align the jaws across the body near the middle, or across the flat crimped end if the body is too soft."
    - "Here the target is a toothpaste tube, possibly still in its box. Its flat shape fits easily in the gripper; place the fingers on both sides of the body and close across it."
    - "The object is a tube of toothpaste. Grip it across its width, close to the centre of its length, using gentle pressure so the contents are not squeezed out."
  soap:
    - "The object is a bar of soap: a smooth, rounded rectangular block. Grasp it across its narrow side near the middle, closing the fingers on opposite faces, with firm pressure because soap is slippery."
    - "Soap bars vary in colour and shape, but they are all compact, solid blocks with rounded edges. The general strategy is to grasp across the short dimension of the bar, with the fingers on its long sides."
    - "This is a bar of soap, possibly in a wrapper or box. Lower the gripper over its centre and close across its width, which easily fits within the gripper opening."
    - "A soap bar is dense and can be very slippery. Align the jaws across the bar's short axis at its middle and close firmly so both fingers contact its sides evenly."
    - "Here the target is a piece of soap. Its oval or rectangular outline has a clear narrow direction; straddle the bar across that direction and close the fingers firmly."
    - "The object is a soap bar or a small soap dispenser. For a bar, grip across its narrow side; for a dispenser, grasp across the body just below the pump."
  glasses:
    - "The object is a pair of glasses: lenses held in a frame joined by a bridge, with thin temple arms. Grasp them by the bridge or by a temple arm, closing the fingers across it, and never grasp the lenses."
    - "Glasses vary in frame style and colour, but they all have a front frame holding the lenses and a pair of folding arms. The general strategy is to grasp the bridge between the lenses, with the fingers closing across it gently."
    - "This is a pair of eyeglasses. The frame is light and delicate, and the lenses must not be touched. Lower the gripper over the bridge or a folded temple arm and close across it gently."
    - "Eyeglasses consist of a thin frame and a pair of arms that may be folded or open. Align the jaws across a temple arm near its hinge, or across the bridge, and avoid any contact with the lenses."
    - "Here the target is a pair of glasses. Their thin frame offers only small grasp points: the bridge and the arms. Grip the bridge from above, closing the fingers across it with low force."
    - "The object is a pair of spectacles, a fragile item with lenses in a frame. Grasp a temple arm or the bridge, orienting the fingers across the part being held, and keep the closing force low to avoid bending the frame."
  sunglasses:
    - "The object is a pair of sunglasses: dark lenses in a frame, a nose bridge and a pair of temple arms. Grasp them by the bridge or a temple arm, closing the fingers across it, and do not grasp the lenses."
    - "Sunglasses vary in frame shape and colour, but they share tinted lenses, a central bridge and folding arms. The general strategy is to grasp the bridge or the thick part of an arm near its hinge, with the fingers closing across it."
    - "This is a pair of sunglasses, a light and delicate accessory. Lower the gripper over the bridge between the lenses and close across it gently, avoiding pressure on the lenses."
    - "Sunglasses have a plastic or metal frame and a pair of arms that usually fold behind the lenses. Align the jaws across a temple arm near its hinge, where the frame is strongest, and grip with low force."
    - "Here the target is sunglasses. The lenses are large and easily scratched, while the frame is thin. Grasp the bridge or an arm, closing the fingers across it, rather than pinching the lenses."
    - "The object is a pair of shades with dark lenses and a thin frame. Position the fingers on both sides of the bridge and close across it gently, or grasp a folded arm if the bridge is hard to reach."
  # ---------------------------------------------------------------- accessories and clothing
  watch:
    - "The object is a watch: a small round or square case with a strap or bracelet attached to opposite sides. Grasp it by the case, closing the fingers across the case's width, or across a thick part of the strap."
    - "Watches vary in style, but they all have a rigid case holding the dial and a flexible band. The general strategy is to grasp the case, which is compact and solid, with the fingers closing across it."
    - "This is a wristwatch lying flat. Its band is flexible and may be curled, while the case is rigid. Lower the gripper over the case and close across its sides, avoiding pressure on the glass face."
    - "A watch has a dense metal or plastic case and a strap of leather, rubber or metal links. Align the jaws across the case, where the strap attaches, and grip firmly."
    - "Here the target is a watch. Its strap forms a loop or lies in a line, and the case sits in the middle. Place the fingers on both sides of the case and close across it."
    - "The object is a watch with a face and a band. Grip the case across its width, or grasp the band next to the case if the case is too low to reach, orienting the fingers across the band."
  wallet:
    - "The object is a wallet: a flat, folded rectangle of leather or fabric. Grasp it by an edge, preferably the folded spine, closing the fingers across the wallet's thickness so both layers are held together."
    - "Wallets vary in size and material, but they are all thin, soft, rectangular objects. The general strategy is to grasp the folded edge or, for a small wallet, to close across its narrow side near the middle."
    - "This is a wallet lying flat. Its folded spine is the stiffest part and gives a clear edge to hold. Lower the gripper over the spine and close across it, pinching the leather firmly."
    - "A wallet is flat and slightly flexible, with contents that add thickness. Align the jaws across an edge of the wallet and grip its full thickness, choosing the middle of the longer edge for balance."
    - "Here the target is a wallet or card holder. If it is narrow, straddle its short width and close across it; if it is wide, pinch its edge between the fingers."
    - "The object is a folded wallet. Grip it by its spine or a long edge, orienting the fingers across the wallet's thickness, and close firmly so it does not slip."
  purse:
    - "The object is a purse: a soft bag with a flexible body and a strap or short handle. Grasp it by the handle or strap near its middle, closing the fingers across the strap's width."
    - "Purses vary in size and style, but most have a soft body, a closure and a handle. The general strategy is to grasp the handle or the strap, with the fingers closing across it, since the soft body deforms."
    - "This is a purse or handbag. Its body is wide and deformable, while its handle is a narrow loop. Lower the gripper over the handle at its middle and close across it."
    - "A purse has fabric or leather walls, often with a zipper along its opening. If no handle is available, align the jaws across the zipper seam and pinch it firmly near its middle."
    - "Here the target is a small purse or pouch. Small pouches can be grasped across their narrow side, while larger bags should be lifted by the strap, closing the fingers across it."
    - "The object is a handbag with a strap. Grip the strap or handle across its width, choosing a point in line with the bag's centre of mass so it hangs evenly when lifted."
  belt:
    - "The object is a belt: a long, flexible strap with a rigid metal buckle at one end. Grasp it by the buckle, closing the fingers across the buckle's frame, or pinch a section of the strap."
    - "Belts vary in length and material, but they all combine a flat leather or fabric strap with a buckle. The general strategy is to grasp the buckle or a coiled section of the strap, with the fingers closing across it."
    - "This is a belt, which may be coiled, looped or laid out straight. Lower the gripper over the buckle and close across its frame, since the strap is flexible and thin."
    - "A belt is long and floppy, with most of its rigidity in the buckle. Align the jaws across the strap's width near the buckle, or across the buckle itself, and grip firmly."
    - "Here the target is a belt. If it is rolled up, grasp across the roll near its centre; if it is loose, grip the buckle, closing the fingers across it."
    - "The object is a belt with a buckle and a strap. Grip the buckle or the strap next to it, orienting the fingers across the strap's width so it is held securely."
  hat:
    - "The object is a hat: a soft or stiff crown with a brim around it or a visor on one side. Grasp it by the brim or visor, closing the fingers across the brim's thickness, or pinch the crown's fabric."
    - "Hats vary in style and material, but they all have a crown that covers the head and often a brim. The general strategy is to grasp the edge of the brim or visor, with the fingers closing across it."
    - "This is a hat or cap. Its crown is hollow and deformable, so it is a poor grasp target. Lower the gripper over the brim and close across its thin edge to lift the hat."
    - "A hat has a dome-shaped crown and a flat brim or a stiff visor. Align the jaws across the visor or brim at its middle and pinch it firmly, which keeps the hat balanced."
    - "Here the target is a cap with a visor. The visor is stiff and flat, which makes it an ideal grasp point. Place the fingers on both sides of the visor's edge and close across it."
    - "The object is a soft hat, such as a beanie, or a brimmed hat. For a beanie, pinch a fold of the fabric near the centre; for a brimmed hat, grip the brim edge between the fingers."
  glove:
    - "The object is a glove: a flat, flexible, hand-shaped piece of fabric, leather or rubber with finger sections and a cuff. Grasp it by the cuff or the palm, closing the fingers across the material to pinch it."
    - "Gloves vary in size and material, but they are all soft, deformable and lie flat. The general strategy is to pinch the glove at the palm, near its centre of mass, closing the fingers across the fabric, or to grip the cuff."
    - "This is a glove lying flat. Its finger sections are thin and floppy, while the palm and cuff contain more material. Lower the gripper over the palm and close across it, pinching the layers together."
    - "A glove is light and flexible and has no rigid parts. Align the jaws across the cuff or the wrist section, which is narrower than the palm, and close firmly to pinch the fabric."
    - "Here the target is a glove. Avoid grasping a single glove finger, which would let it dangle; instead straddle the wrist or the palm and close the fingers across it."
    - "The object is a work glove or a kitchen mitt. Grip it across its narrow wrist section near the centre of mass, closing the fingers until the soft material is firmly held."
  shoe:
    - "The object is a shoe: a closed, elongated piece of footwear with a sole, an upper and an opening above the heel. Grasp it by the heel counter, closing the fingers across the heel, or pinch the rim of the opening."
    - "Shoes vary in style and colour, but they all have a stiff sole, a hollow upper and a heel. The general strategy is to grasp the heel counter or the rim of the foot opening, with the fingers closing across the shoe's width there."
    - "This is a shoe, whose body is too long to span but narrow at the heel. Lower the gripper over the heel and close across it, or place one finger inside the opening and pinch its edge."
    - "A shoe has a stiff heel cup and a softer front section. Align the jaws across the shoe's long axis at the heel counter, where the material is firm, and grip securely."
    - "Here the target is a shoe. Its opening is surrounded by a padded collar that is easy to pinch. Straddle the collar with the fingers and close across it, or grasp across the heel."
    - "The object is a sneaker or leather shoe. Grip it around the heel counter, orienting the fingers across the shoe's width so the stiff heel keeps the grasp stable."
  sandal:
    - "The object is a sandal: a flat sole with straps across its footbed. Grasp it by a strap, closing the fingers across the strap, or pinch the edge of the sole near the heel."
    - "Sandals vary in design, but they all consist of a thin sole held to the foot by straps. The general strategy is to grasp a thick strap or the sole's edge, with the fingers closing across it."
    - "This is a sandal, an open shoe with a flat footbed. Lower the gripper over the main strap and close across it, since the flat sole offers little height to hold from above."
    - "A sandal is long and flat, with straps forming loops over the footbed. Align the jaws across the strap near the middle of the sandal, close to its centre of mass, and grip firmly."
    - "Here the target is a sandal or flip-flop. Its strap rises above the sole and gives a convenient grasp point. Straddle the strap with the fingers and close across it."
    - "The object is a sandal with a rubber or leather sole. Grip it across the sole's narrow heel, or pinch the strap, orienting the fingers across the part being held."
  towel:
    - "The object is a towel: a soft, flexible rectangle of fabric that may be folded or crumpled. Grasp it at a fold or a raised wrinkle near its centre, closing the fingers to pinch the fabric together."
    - "Towels vary in size and thickness, but they are all deformable pieces of cloth with no fixed shape. The general strategy is to pinch a fold or edge of the towel, with the fingers closing across the fold."
    - "This is a towel or cloth lying on the surface. Lower the gripper onto a thick, folded part and close the fingers across it, gathering enough fabric for a secure hold."
    - "A towel is soft and compressible, so a firm pinch on a fold is more reliable than a wide grasp. Align the jaws across the highest fold near the middle of the towel and close fully."
    - "Here the target is a towel. If it is folded into a neat stack, grasp across its folded edge or narrow side; if it is crumpled, pinch a raised ridge of fabric."
    - "The object is a piece of cloth such as a towel or rag. Grip a fold of the fabric near the centre of mass, orienting the fingers across the fold so they trap several layers."
  sponge:
    - "The object is a sponge: a soft, porous rectangular block, sometimes with a stiff scrubbing layer. Grasp it across its narrow side near the middle, closing the fingers on opposite faces and compressing it slightly."
    - "Sponges vary in colour and size, but they are all light, compressible blocks. The general strategy is to grasp across the short dimension of the sponge, with the fingers squeezing its sides."
    - "This is a sponge, a squishy block with flat faces. Lower the gripper over its centre and close across its width; the sponge will compress, which helps the grasp hold."
    - "A sponge is deformable and very light, so the grip does not need to be strong. Align the jaws across the sponge's short axis at its middle and close until the sides are slightly squeezed."
    - "Here the target is a kitchen sponge. Its rectangular outline has a clear narrow direction; straddle the sponge across that direction and close the fingers into the soft material."
    - "The object is a cleaning sponge. Grip it across its width rather than its length, close to its centre, pressing into the soft material for a stable hold."
  # ---------------------------------------------------------------- toys
  toy:
    - "The object is a toy: a small plastic or wooden item with an irregular shape. Grasp it across its narrowest solid part near its centre of mass, closing the fingers on opposite sides of the body."
    - "Toys vary widely in shape, colour and material, but most have a main body with protruding parts. The general strategy is to grasp the compact main body rather than thin protrusions, with the fingers closing across its narrowest width."
    - "This is a toy, an object made for play that may have wheels, limbs or knobs. Lower the gripper over its sturdiest central part and close across it, avoiding small parts that could break off."
    - "A toy is usually light and irregular. Align the jaws across the toy's shortest dimension near its middle, where it is thick and rigid, and close with moderate force."
    - "Here the target is a plastic toy. Its shape may be complex, but there is usually a solid core that fits in the gripper. Straddle that core with the fingers and close across it."
    - "The object is a children's toy. Grip it across its narrow side near its centre, choosing flat or parallel surfaces where possible, so the grasp does not slip."
  ball:
    - "The object is a ball: a round, symmetric sphere that can roll easily. Grasp it across its diameter through the centre, closing the fingers on opposite sides of the ball, provided it is small enough for the gripper."
    - "Balls vary in size, material and colour, but they are all spherical. The general strategy is to grasp across the ball's centre, with the fingers closing on its equator, so the contacts are directly opposed."
    - "This is a ball, a smooth sphere of rubber, plastic or foam. Lower the gripper until the fingers are level with the middle of the ball and close across it firmly."
    - "A ball has no preferred orientation, so the grasp direction can be chosen freely. Align the jaws across the ball's centre and close quickly and evenly, before it can roll away."
    - "Here the target is a ball. Soft balls compress under pressure, which helps the grip, while hard balls need precise centring. Place the fingers on both sides of the ball and close across its middle."
    - "The object is a small ball such as a tennis ball or a toy ball. Grip it through its centre, across its full width, with moderate force so it does not squeeze out of the fingers."
  stuffed_animal:
    - "The object is a stuffed animal: a soft, plush toy with a body, a head and limbs. Grasp it by the body or the neck, closing the fingers across its narrowest soft part near the centre of mass."
    - "Stuffed animals vary in shape and size, but they are all soft, deformable toys filled with stuffing. The general strategy is to grasp the torso or the neck, with the fingers closing across it and compressing the plush."
    - "This is a plush toy, a cuddly figure with a rounded body and floppy limbs. Lower the gripper over its torso and close across it firmly, since the soft material compresses a lot."
    - "A stuffed animal is light and squishy and has no rigid parts. Align the jaws across the toy's body near its middle, where most of its mass is, and close until the plush is firmly held."
    - "Here the target is a stuffed animal. Grasping a single ear or paw would let it dangle, so straddle the neck or the torso with the fingers and close across it."
    - "The object is a teddy bear or another soft toy. Grip it across its waist or neck, choosing the narrowest part of the body near its centre, and squeeze firmly."
  toy_car:
    - "The object is a toy car: a small, rigid vehicle model with a body and wheels. Grasp it across the body's narrow width, closing the fingers on the sides of the car near its middle."
    - "Toy cars vary in size and colour, but they all have a compact, elongated body mounted on wheels. The general strategy is to grasp across the car's width near its centre of mass, with the fingers pressing on its sides."
    - "This is a toy car, which may rest on its wheels or on its side. Lower the gripper over the middle of the body and close across it, perpendicular to its length."
    - "A toy car rolls easily, so the grasp must be quick and centred. Align the jaws across the car's long axis at the middle of its body and grip firmly."
    - "Here the target is a toy vehicle. Its wheels are small and may spin, so grasp the solid body instead, placing the fingers on both sides of the car and closing across it."
    - "The object is a model car or truck. Grip it across its narrow sides, close to the centre of the body, so it stays level when lifted."
  action_figure:
    - "The object is an action figure: a small posable doll with a torso, a head, arms and legs. Grasp it by the torso, closing the fingers across the body's narrow width near the centre of mass."
    - "Action figures vary in character and size, but they all have a humanlike shape with thin limbs. The general strategy is to grasp the torso or the hips, with the fingers closing across the figure's body."
    - "This is an action figure or doll. Its limbs are thin and may bend, so lower the gripper over the torso and close across it, which is the most solid part."
    - "An action figure is long and narrow, with its mass concentrated in the torso. Align the jaws across the figure's long axis at the chest or waist and grip firmly."
    - "Here the target is a toy figure. Grasping an arm or leg could bend or break it, so straddle the torso with the fingers and close across it."
    - "The object is a plastic figurine. Grip it across the body near its middle, orienting the fingers across the narrow side of the torso, and close with moderate force."
  block:
    - "The object is a toy block: a small, rigid cube or rectangular prism with flat faces. Grasp it across a pair of opposite faces, closing the fingers across the block's narrowest width near the middle."
    - "Blocks vary in colour, size and material, but they are all solid shapes with flat, parallel sides. The general strategy is to grasp across the block's short dimension, with the fingers pressing on opposite faces."
    - "This is a building block, a compact piece of wood or plastic. Lower the gripper over its centre and close across it, aligning the fingers with a pair of parallel faces."
    - "A block's flat sides give a very stable contact for a parallel gripper. Align the jaws across its narrowest side and close firmly so both fingers contact the faces fully."
    - "Here the target is a block or brick. If it is elongated, grasp across its short side at the middle; if it is a cube, any pair of opposite faces works."
    - "The object is a wooden or plastic block. Grip it across a pair of parallel faces near its centre, orienting the fingers square to its edges."
  dice:
    - "The object is a die: a small cube with dots on each face and rounded corners. Grasp it across a pair of opposite faces, closing the fingers across the cube's width."
    - "Dice vary in size and colour, but standard ones are small, solid cubes. The general strategy is to grasp across a pair of parallel faces, with the fingers aligned square to the cube's edges."
    - "This is a die, a tiny and light cube. Lower the gripper carefully over its centre and close across it, aligning the fingers with the cube's sides so it does not rotate."
    - "A die is very small, so the grasp must be precise. Align the jaws with a pair of opposite faces and close until both fingers touch them evenly, then lift it straight up."
    - "Here the target is a die or a pair of dice. Grasp a single die across its opposite faces, placing the fingers on both sides of the cube and closing across it."
    - "The object is a gaming die. Grip it across its width through its centre, with the fingers parallel to its faces, using light but firm pressure."
