"""The workcell's composition, above every stage: its file's schema and sources, the hand-eye
section, the backend registry, the context backends build from, and its parts built (``build``)."""
