"""Contact control: the grasp of eqs. (19)-(27), the contact law, the friction-cone QP, the grip-load coupling, the support and carried-load estimates, the grasp IK and rotations (numerics)."""
