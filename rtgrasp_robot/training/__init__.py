"""Reasoning Tuning: projector pre-training and LoRA fine-tuning on the built dataset."""
