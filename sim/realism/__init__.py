"""Sensor and motor models of a legged run: sensor noise, the pose estimator and delay line,
domain randomization, what preceded a fall."""
