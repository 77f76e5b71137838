"""Model construction and loading for the RT-Grasp predictor (torch and transformers load lazily)."""
