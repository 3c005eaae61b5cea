# Temporal Target Selector and Spatial Only (perception::SelectorConfig). Defaults are the
# paper's (Sec. IV "Target selection") and MACHINE-FACTS.md's benchmark configuration; values
# the paper does not give are marked "autodig".
candidates:
  # Pile mask.
  min_soil_height_m: 0.15
  min_confidence: 0.70
  min_points: 3
  # Morphology [cells, odd] and component size (autodig).
  open_kernel_cells: 3
  close_kernel_cells: 3
  min_component_cells: 4
  # Eligibility.
  rel_height_min: 0.15
  rel_height_max: 0.80
  slope_min_deg: 10.0
  slope_max_deg: 45.0
  min_clearance_m: 0.15      # autodig: drops the pile's outer ring of cells
  clearance_norm_m: 0.40     # autodig: e = min(1, clearance / 0.40 m)
  fit_radius_cells: 1        # autodig: 3x3 plane fit
  min_support_cells: 6       # autodig: of the 9 window cells, valid and in the mask
  thickness_norm_m: 0.5      # autodig: span of the height clip
  roughness_norm_m: 0.05     # autodig
  # Score weights and threshold.
  w_height: 0.35
  w_confidence: 0.25
  w_clearance: 0.20
  w_rel_height: 0.10
  w_roughness: 0.10
  min_score: 0.45
temporal:
  # 3 cells = 0.30 m on 10-cm maps (MACHINE-FACTS: "maximum target jump considered 0.30 m").
  association_radius_cells: 3
  confirm_frames: 3
  replace_margin: 0.10
  max_dropout_frames: 10
