"""The ``grconvnet`` predictor: GR-ConvNet (Kumra et al. 2020), a generative residual CNN on RGB-D."""
