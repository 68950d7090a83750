# The Fast DDS transport (optional): see the transport issue. Nothing is built here yet.
