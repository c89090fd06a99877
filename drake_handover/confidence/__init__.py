"""The confidence of contact: eq. (8)'s probability models, the windows, the motion-compensated trend and the switching rules (numerics)."""
