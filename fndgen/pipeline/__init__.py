"""`fndgen build` and `fndgen check`: model -> laws -> emitted C -> compiled library, staged into -o
(assemble), and the same preparation without C (check)."""

from fndgen.pipeline.assemble import (EULER_LOCK_MARGIN, SINGULAR_THRESHOLD, build, check_output_folder,  # noqa: F401
                                      generate, prepare, reference_configuration_problem, singular_tasks)
