"""`fndgen build` and `fndgen check`: model -> laws -> emitted C -> compiled library, staged into -o."""
