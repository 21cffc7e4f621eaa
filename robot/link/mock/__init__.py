"""The mock IRC5 controller and its servo model."""
