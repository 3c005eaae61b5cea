# The soil defaults with the truck (on its scale) moved to where this machine can dump into it.
# Loaded over the defaults (missing keys keep assets/soil/default.yaml's values); sim::SoilSim
# moves the scene's truck body to the same place in its private model.
#
# Why: with the scene's truck at (-0.2, -1.4) the bed's inner edge is 1.15 m from the swing
# axis, while the bucket pivot reaches at most ~1.15 m (URDF + cylinder strokes), and the curl
# range cannot hold a carrying pitch with the stick out and the boom up (the bucket joint is at
# its curl stop). Opening the bucket pours over the teeth, on the machine side of the pivot, so
# no dump from a reachable pose lands in that bed. Here the bed spans 0.6-1.1 m from the axis.
truck:
  center_x: -0.2
  center_y: -0.85
