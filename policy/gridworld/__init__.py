"""The Gymnasium grid world and the paper's eight rewards."""
