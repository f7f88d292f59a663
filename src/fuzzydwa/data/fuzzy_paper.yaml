# Fuzzy weight controller of Sun et al., "Local Path Planning for Mobile Robots Based on Fuzzy
# Dynamic Window Algorithm" (Sensors 2023), section 3.2.1; loaded by
# fuzzydwa.fuzzy.FuzzyWeightController.from_yaml and equal to FuzzyWeightController.paper().
#
# The paper does not print its membership functions (Figure 3), so these are SPEC section 3's
# default: trapezoids at both ends and a triangle in the middle, splitting each domain evenly.
# Schema: inputs {dist_goal, dist_obstacle} and outputs {alpha, beta, gamma}, each with
# domain [lo, hi] and sets {NAME: {kind: trapezoid|triangle, points: [...]}}; rules name one set
# of every variable. Unknown keys are errors.

inputs:
  dist_goal:                # distance to the current target, m (clipped to the domain)
    domain: [0.0, 4.0]
    sets:
      PS: {kind: trapezoid, points: [0.0, 0.0, 1.0, 2.0]}
      PM: {kind: triangle, points: [1.0, 2.0, 3.0]}
      PB: {kind: trapezoid, points: [2.0, 3.0, 4.0, 4.0]}
  dist_obstacle:            # distance to the nearest sensed obstacle, m (clipped)
    domain: [0.0, 2.0]
    sets:
      PS: {kind: trapezoid, points: [0.0, 0.0, 0.5, 1.0]}
      PM: {kind: triangle, points: [0.5, 1.0, 1.5]}
      PB: {kind: trapezoid, points: [1.0, 1.5, 2.0, 2.0]}

outputs:
  alpha:                    # heading weight
    domain: [0.0, 1.0]
    sets:
      PS: {kind: trapezoid, points: [0.0, 0.0, 0.25, 0.5]}
      PM: {kind: triangle, points: [0.25, 0.5, 0.75]}
      PB: {kind: trapezoid, points: [0.5, 0.75, 1.0, 1.0]}
  beta:                     # clearance weight
    domain: [0.0, 1.0]
    sets:
      PS: {kind: trapezoid, points: [0.0, 0.0, 0.25, 0.5]}
      PM: {kind: triangle, points: [0.25, 0.5, 0.75]}
      PB: {kind: trapezoid, points: [0.5, 0.75, 1.0, 1.0]}
  gamma:                    # velocity weight (the planner caps it at 0.3, not this controller)
    domain: [0.0, 1.0]
    sets:
      PS: {kind: trapezoid, points: [0.0, 0.0, 0.25, 0.5]}
      PM: {kind: triangle, points: [0.25, 0.5, 0.75]}
      PB: {kind: trapezoid, points: [0.5, 0.75, 1.0, 1.0]}

# Table 1: IF dist_goal AND dist_obstacle THEN alpha, beta, gamma.
rules:
  - {dist_goal: PS, dist_obstacle: PS, alpha: PB, beta: PM, gamma: PS}
  - {dist_goal: PS, dist_obstacle: PM, alpha: PB, beta: PM, gamma: PS}
  - {dist_goal: PS, dist_obstacle: PB, alpha: PB, beta: PS, gamma: PS}
  - {dist_goal: PM, dist_obstacle: PS, alpha: PS, beta: PB, gamma: PS}
  - {dist_goal: PM, dist_obstacle: PM, alpha: PM, beta: PM, gamma: PS}
  - {dist_goal: PM, dist_obstacle: PB, alpha: PM, beta: PS, gamma: PB}
  - {dist_goal: PB, dist_obstacle: PS, alpha: PS, beta: PB, gamma: PS}
  - {dist_goal: PB, dist_obstacle: PM, alpha: PM, beta: PM, gamma: PM}
  - {dist_goal: PB, dist_obstacle: PB, alpha: PB, beta: PS, gamma: PB}
