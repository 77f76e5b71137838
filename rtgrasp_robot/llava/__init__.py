"""The LLaVA-family model of the RT-Grasp predictor, as code: building a tiny one, loading, checking
and exporting a model folder (torch and transformers load lazily). The weights live in the
repository's ``models/`` folder."""
