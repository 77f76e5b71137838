# accelerate launch --config_file accelerate_deepspeed.yaml -m rtgrasp_robot train ...
# DeepSpeed ZeRO-2 from the JSON next to this file (pip install deepspeed on the GPU machine).
# Set num_processes to the GPU count; run from the repository root or give an absolute path.
compute_environment: LOCAL_MACHINE
distributed_type: DEEPSPEED
num_machines: 1
machine_rank: 0
num_processes: 8
use_cpu: false
deepspeed_config:
  deepspeed_config_file: rtgrasp_robot/training/configs/deepspeed_zero2.json
  zero3_init_flag: false
