# Settings shared by every experiment (included with `base: ../base.yaml`).
seed: 0
threads: 0        # LibTorch intra-op threads; 0 = all cores
blas_threads: 0   # 0 = auto: `threads` for an OpenMP OpenBLAS (one shared pool), 1 for a pthread one
device: cpu
