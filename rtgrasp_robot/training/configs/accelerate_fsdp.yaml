# accelerate launch --config_file accelerate_fsdp.yaml -m rtgrasp_robot train ...
# FSDP2, one decoder or encoder layer per shard unit, activation checkpointing inside FSDP
# (train turns the Trainer's own checkpointing off under FSDP). Set num_processes to the GPU count.
compute_environment: LOCAL_MACHINE
distributed_type: FSDP
num_machines: 1
machine_rank: 0
num_processes: 8
mixed_precision: bf16
use_cpu: false
fsdp_config:
  fsdp_version: 2
  fsdp_auto_wrap_policy: TRANSFORMER_BASED_WRAP
  fsdp_transformer_layer_cls_to_wrap: LlamaDecoderLayer,CLIPEncoderLayer
  fsdp_reshard_after_forward: true
  fsdp_activation_checkpointing: true
  fsdp_cpu_ram_efficient_loading: false
  fsdp_state_dict_type: FULL_STATE_DICT
