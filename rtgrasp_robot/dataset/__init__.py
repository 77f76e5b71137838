"""The Reasoning Tuning VLM Grasp dataset, built from the Cornell Grasp dataset."""
