# Settings shared by every experiment (included with `base: ../base.yaml`).
seed: 0
threads: 0        # LibTorch intra-op threads; 0 = all cores
blas_threads: 1   # OpenBLAS's own pool; >1 oversubscribes 2 cores next to LibTorch's threads
device: cpu
