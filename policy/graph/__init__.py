"""The exploration graph the GATv2 policy reads: the paper's (``paper``) and ours (``extended``)."""
