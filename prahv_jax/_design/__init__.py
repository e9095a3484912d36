"""Differentiable design studies: gradients from shape to trim, stability and the glide (issue 9)."""
