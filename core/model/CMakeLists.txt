# libtorch model: see the model module
