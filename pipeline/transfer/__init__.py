"""Human-to-humanoid motion transfer (thesis ch. 6): scaling, the LIPM CoG plan, the CoG-Jacobian IK."""
