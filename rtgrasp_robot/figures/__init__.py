"""Pictures of trials and figures of sessions: a trial's crop with its grasp, a session's contact
sheet, and the report's per-object figure."""
