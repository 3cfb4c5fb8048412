# A fingertip contact of a grasp. Frame: the object frame of the enclosing Grasp.
string finger                     # finger name from the hand description
geometry_msgs/Point position      # contact point on the object surface (m)
geometry_msgs/Vector3 normal      # outward unit surface normal; the finger pushes along -normal
float64 curvature_score           # 1 - normalised mean curvature, in [0, 1]; higher is flatter
