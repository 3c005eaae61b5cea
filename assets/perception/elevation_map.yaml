# Elevation map of the pile (perception::ElevationMapConfig). Paper, Sec. IV "Offline target
# stability": machine-frame X in [0.3, 2.0], Y in [-0.9, 1.4], Z in [-1.0, -0.5] m, 10-cm cells,
# confidence >= 0.70 and at least three points per cell.
x_min: 0.3
x_max: 2.0
y_min: -0.9
y_max: 1.4
cell_m: 0.1
# Height clip [m], applied before the cell maximum.
z_min: -1.0
z_max: -0.5
min_points: 3
min_confidence: 0.70
# confidence = (1 - exp(-n / confidence_n0)) * exp(-0.5 * (height_std / confidence_spread_m)^2)
confidence_n0: 2.0
confidence_spread_m: 0.08
# Ground height where the pre-motion floor observation saw nothing [m].
default_floor_z: -1.0
