# accelerate launch --config_file accelerate_ddp.yaml -m rtgrasp_robot train ...
# One machine, one process per GPU; set num_processes to the GPU count.
compute_environment: LOCAL_MACHINE
distributed_type: MULTI_GPU
num_machines: 1
machine_rank: 0
num_processes: 8
mixed_precision: bf16
use_cpu: false
