# A contact of a grasp. Frame: the object frame of the enclosing Grasp.
string finger                     # finger name from the hand description
string link                       # the hand link touching there: the finger's pad link for a
                                  # fingertip contact, any phalanx for a closing-sweep contact
geometry_msgs/Point position      # contact point on the object surface (m)
geometry_msgs/Vector3 normal      # outward unit surface normal; the finger pushes along -normal
float64 curvature_score           # 1 - normalised mean curvature, in [0, 1]; higher is flatter
