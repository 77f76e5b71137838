"""The workcell's composition: its parts built from a workcell configuration."""
