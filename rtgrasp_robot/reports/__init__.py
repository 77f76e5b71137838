"""What a session's record says, in words and pictures: the comparison of sessions (``report``),
a session's summary table and its success plot."""
