"""The ``mock`` driver: kinematic execution, with the hand acting in a simulated world."""
