"""Models of the bodies the stepper moves."""
