# Physics validation of one grasp: MuJoCo, DexGraspBench protocol (README, "Physics").
bool validated           # false: the grasp was not replayed (every other field is zero)
bool success             # held in all six load directions
uint8 directions_held    # 0..6, in the order -x +x -y +y -z +z, stopping at a failure
float64 max_shift        # m: largest displacement of the object's centre of mass
float64 max_turn_deg     # degrees: largest rotation of the object
float64 penetration      # m: deepest hand-object penetration at the grasp posture
uint8 tips_touching      # listed contacts touched by their fingertip after the squeeze
