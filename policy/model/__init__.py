"""The trained model used at inference: networks, numpy inference, checkpoints, ONNX export."""
