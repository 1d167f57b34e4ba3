"""Controllers that run: state-space forms for the simulation engine, and
(later) the digital difference-equation controllers and the cascade."""
