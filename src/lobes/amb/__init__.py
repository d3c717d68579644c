"""The AMB spindle: rigid rotor, magnetic bearings, controllers and the closed loop."""
