"""Commands on the learned policy: training, grid-world evaluation, ONNX export."""
