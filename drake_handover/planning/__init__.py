"""Free-space planning: the virtual object of eqs. (14)-(16), the intercept estimate, the mocap's object filter, trajectories, the phase logic and the person's path (numerics)."""
