"""The ``femto`` camera: an Orbbec Femto Bolt (the Azure Kinect's successor) through pyorbbecsdk2."""
