"""Region membership: which contact candidates keep every combination inside the family (eqs. 30-35)."""
