"""FastHand training side: synthetic data engine, dataset loaders, training and evaluation."""
