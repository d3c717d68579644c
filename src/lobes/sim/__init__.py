"""Time-domain simulation: the milling cut (``lobes verify``) and the AMB control loop."""
