"""Generated protobuf and gRPC code for proto/pam/v1."""
