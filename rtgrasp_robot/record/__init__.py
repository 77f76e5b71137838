"""What a session records: the journal of trials (one typed line each, with its outcome's status
and reason) and the Rerun log of each trial (one ``.rrd``, written phase by phase and read back)."""
