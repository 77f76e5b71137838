"""The weight-free ``geometric`` baseline: principal axes of the object's top surface."""
