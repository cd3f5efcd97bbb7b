"""Matrix models: N-DOF friction-contact models from mass, damping and stiffness matrices
(placeholder of branch h15-speed; the lead takes h15-core's file)."""
