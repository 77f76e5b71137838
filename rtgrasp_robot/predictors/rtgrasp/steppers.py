"""One forward pass of a LLaVA model's language model on a key-value cache: what the lean decode
loop (:mod:`rtgrasp_robot.predictors.rtgrasp.decoding`) runs once per token.

Two kinds, chosen per model by :func:`make_stepper` from the :data:`STEPPERS` registry:

* ``llama``: the decoder layers written out with the model's own weights and its own rotary
  table on a preallocated cache, the same torch operations in the same order as transformers'
  Llama modules with SDPA attention, so the logits are the same bit for bit, without the
  modules' per-call Python (output capture, mask building, cache bookkeeping, deprecation
  wrappers). It takes plain ``nn.Linear`` layers only: a PEFT-wrapped or quantised model goes to
  the next kind.
* ``modules``: the language model's own forward on a transformers ``DynamicCache``, for any
  other model.

Both start from the cache of a prefill that transformers ran (the image and the prompt), and
take any number of new tokens a pass (the pose phase feeds the re-tokenised reasoning at once).
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar

from rtgrasp_robot.errors import MissingExtraError


def _torch() -> Any:
    try:
        import torch
    except ImportError:
        raise MissingExtraError("torch", "core") from None
    return torch


def llava_parts(model: Any) -> tuple[Any, Any]:
    """The language model (decoder stack without head) and the head of a LLaVA model, through a
    PEFT wrapper if there is one."""
    base = model.get_base_model() if hasattr(model, "get_base_model") else model
    return base.model.language_model, base.lm_head


class Stepper(abc.ABC):
    """Forward passes of one sequence on its key-value cache.

    Attributes:
        length: Tokens in the cache.
    """

    name: ClassVar[str]
    registry: ClassVar[dict[str, type[Stepper]]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" in cls.__dict__:
            Stepper.registry[cls.name] = cls

    length: int

    @abc.abstractmethod
    def __init__(self, model: Any) -> None:
        """Bind to a model that :meth:`supports` accepts."""

    @classmethod
    @abc.abstractmethod
    def supports(cls, model: Any) -> bool:
        """Whether this kind can run ``model`` and give transformers' own logits."""

    @abc.abstractmethod
    def start(self, cache: Any, length: int, capacity: int) -> None:
        """Take over a transformers cache of ``length`` tokens (from a prefill), with room for
        ``capacity`` tokens in all."""

    @abc.abstractmethod
    def crop(self, length: int) -> None:
        """Forget every token from ``length`` on."""

    @abc.abstractmethod
    def forward(self, token_ids: Any) -> Any:
        """Append ``token_ids`` ((1, n) long) to the cache; the float32 logits after the last one, (1, vocab)."""

    @abc.abstractmethod
    def export(self) -> Any:
        """The cache as a transformers ``DynamicCache`` (for a decoder that continues with generate)."""


class ModuleStepper(Stepper):
    """The language model's own modules on a ``DynamicCache``: any LLaVA model."""

    name = "modules"

    def __init__(self, model: Any) -> None:
        self.language_model, self.head = llava_parts(model)
        self.cache: Any = None
        self.length = 0

    @classmethod
    def supports(cls, model: Any) -> bool:
        """Any model."""
        return True

    def start(self, cache: Any, length: int, capacity: int) -> None:
        """See :meth:`Stepper.start`."""
        self.cache, self.length = cache, length

    def crop(self, length: int) -> None:
        """See :meth:`Stepper.crop`."""
        if length < self.length:
            self.cache.crop(length - self.length)  # transformers takes the count to drop, negative
            self.length = length

    def forward(self, token_ids: Any) -> Any:
        """See :meth:`Stepper.forward`."""
        torch = _torch()
        n = token_ids.shape[1]
        positions = torch.arange(self.length, self.length + n, device=token_ids.device).unsqueeze(0)
        out = self.language_model(input_ids=token_ids, cache=self.cache, use_cache=True, position_ids=positions)
        self.length += n
        return self.head(out.last_hidden_state[:, -1:, :])[:, -1, :].to(torch.float32)

    def export(self) -> Any:
        """See :meth:`Stepper.export`."""
        return self.cache


_LLAMA_ROPES = ("default", "linear", "llama3")
"""Rotary kinds whose frequencies do not change with the sequence length, so a table built once
holds the values transformers computes at each call."""


class LlamaStepper(Stepper):
    """A Llama decoder written out on a preallocated cache; transformers' numbers, bit for bit."""

    name = "llama"

    def __init__(self, model: Any) -> None:
        torch = _torch()
        language_model, head = llava_parts(model)
        config = language_model.config
        self.head_weight, self.head_bias = head.weight, head.bias
        self.embed = language_model.embed_tokens.weight
        self.final_norm = (language_model.norm.weight, language_model.norm.variance_epsilon)
        self.layers = [self._layer(layer) for layer in language_model.layers[: config.num_hidden_layers]]
        self.heads = config.num_attention_heads
        self.kv_heads = config.num_key_value_heads
        self.head_dim = language_model.layers[0].self_attn.head_dim
        self.scaling = language_model.layers[0].self_attn.scaling
        self.rotary = language_model.rotary_emb
        self.dtype, self.device = self.embed.dtype, self.embed.device
        self._torch = torch
        self.keys: list[Any] = []
        self.values: list[Any] = []
        self.cos: Any = None  # torch tensors (capacity, head_dim), made by start()
        self.sin: Any = None
        self.length = 0

    @staticmethod
    def _linears(layer: Any) -> tuple[Any, ...]:
        attn, mlp = layer.self_attn, layer.mlp
        return (attn.q_proj, attn.k_proj, attn.v_proj, attn.o_proj, mlp.gate_proj, mlp.up_proj, mlp.down_proj)

    @classmethod
    def _layer(cls, layer: Any) -> tuple[Any, ...]:
        linears = cls._linears(layer)
        mlp = layer.mlp
        return (
            layer.input_layernorm.weight,
            layer.input_layernorm.variance_epsilon,
            *((m.weight, m.bias) for m in linears),
            layer.post_attention_layernorm.weight,
            layer.post_attention_layernorm.variance_epsilon,
            mlp.act_fn,
        )

    @classmethod
    def supports(cls, model: Any) -> bool:
        """A Llama language model with SDPA attention, plain linear layers and a rotary table
        that does not depend on the length."""
        torch = _torch()
        try:
            language_model, head = llava_parts(model)
        except AttributeError:
            return False
        config = getattr(language_model, "config", None)
        if type(language_model).__name__ != "LlamaModel" or config is None:
            return False
        if getattr(config, "_attn_implementation", None) != "sdpa":
            return False
        rope = (getattr(config, "rope_parameters", None) or {}).get("rope_type", "default")
        if rope not in _LLAMA_ROPES:
            return False
        layer_types = {type(layer).__name__ for layer in language_model.layers}
        if layer_types != {"LlamaDecoderLayer"}:
            return False
        linears = [head] + [m for layer in language_model.layers for m in cls._linears(layer)]
        if any(type(m) is not torch.nn.Linear for m in linears):  # a LoRA or quantised layer computes otherwise
            return False
        act = {type(layer.mlp.act_fn).__name__ for layer in language_model.layers}
        return act <= {"SiLUActivation", "SiLU"}

    def start(self, cache: Any, length: int, capacity: int) -> None:
        """See :meth:`Stepper.start`; the cache's tensors are copied into buffers of ``capacity``
        tokens, which grow when a pass needs more."""
        self.keys = [layer.keys[:, :, :length] for layer in cache.layers[: len(self.layers)]]
        self.values = [layer.values[:, :, :length] for layer in cache.layers[: len(self.layers)]]
        self.length = length
        self._reserve(max(capacity, length + 1))

    def _reserve(self, capacity: int) -> None:
        """Buffers for ``capacity`` tokens holding the cached ones, and the rotary table as far."""
        torch = self._torch
        for index in range(len(self.layers)):
            for buffers in (self.keys, self.values):
                old = buffers[index]
                new = torch.empty((1, self.kv_heads, capacity, self.head_dim), dtype=old.dtype, device=old.device)
                new[:, :, : self.length] = old[:, :, : self.length]
                buffers[index] = new
        positions = torch.arange(capacity, device=self.device).unsqueeze(0)
        cos, sin = self.rotary(self.embed[:1].unsqueeze(0), position_ids=positions)
        half = self.head_dim // 2
        # rotate_half(x) * sin == roll(x, half) * sin with its first half negated: a sign moves
        # between factors of a product without changing a bit, and a roll is one operation.
        self.cos, self.sin = cos[0], torch.cat((-sin[0, :, :half], sin[0, :, half:]), dim=-1)  # (capacity, head_dim)

    def crop(self, length: int) -> None:
        """See :meth:`Stepper.crop`."""
        self.length = min(self.length, length)

    @staticmethod
    def _norm(torch: Any, x: Any, weight: Any, eps: float) -> Any:
        dtype = x.dtype
        if dtype != torch.float32:
            x = x.to(torch.float32)
        variance = x.pow(2).mean(-1, keepdim=True)
        x = x * torch.rsqrt(variance + eps)
        return weight * (x if dtype == torch.float32 else x.to(dtype))

    @staticmethod
    def _rotate(torch: Any, x: Any, cos: Any, signed_sin: Any) -> Any:
        return (x * cos) + (torch.roll(x, x.shape[-1] // 2, dims=-1) * signed_sin)

    def _heads(self, x: Any, n: int) -> Any:
        """(1, n, heads * head_dim) as (1, heads, n, head_dim); one token needs no transpose."""
        return x.view(1, n, -1, self.head_dim).transpose(1, 2) if n > 1 else x.view(1, -1, 1, self.head_dim)

    def forward(self, token_ids: Any) -> Any:
        """See :meth:`Stepper.forward`."""
        torch = self._torch
        F = torch.nn.functional
        n = token_ids.shape[1]
        start, end = self.length, self.length + n
        if end > self.keys[0].shape[2]:
            self._reserve(max(end, 2 * self.keys[0].shape[2]))
        hidden = F.embedding(token_ids, self.embed)
        cos, sin = self.cos[start:end][None, None], self.sin[start:end][None, None]
        mask, gqa = None, {}
        if n > 1:  # a chunk after a prefix: each new token sees the prefix and itself
            rows = torch.arange(start, end, device=self.device)[:, None]
            mask = (torch.arange(end, device=self.device)[None, :] <= rows)[None, None]
        groups = self.heads // self.kv_heads
        if groups > 1 and mask is None:
            gqa = {"enable_gqa": True}
        for index, layer in enumerate(self.layers):
            (ln1, eps1, (qw, qb), (kw, kb), (vw, vb), (ow, ob), (gw, gb), (uw, ub), (dw, db), ln2, eps2, act) = layer
            residual = hidden
            x = self._norm(torch, hidden, ln1, eps1)
            q, k, v = self._heads(F.linear(x, qw, qb), n), self._heads(F.linear(x, kw, kb), n), self._heads(F.linear(x, vw, vb), n)
            q, k = self._rotate(torch, q, cos, sin), self._rotate(torch, k, cos, sin)
            self.keys[index][:, :, start:end] = k
            self.values[index][:, :, start:end] = v
            keys, values = self.keys[index][:, :, :end], self.values[index][:, :, :end]
            if groups > 1 and mask is not None:
                keys = keys.repeat_interleave(groups, dim=1)
                values = values.repeat_interleave(groups, dim=1)
            attn = F.scaled_dot_product_attention(
                q, keys, values, attn_mask=mask, dropout_p=0.0, scale=self.scaling, is_causal=False, **gqa
            )
            attn = attn.transpose(1, 2).contiguous().reshape(1, n, -1) if n > 1 else attn.reshape(1, 1, -1)
            hidden = residual + F.linear(attn, ow, ob)
            residual = hidden
            x = self._norm(torch, hidden, ln2, eps2)
            hidden = residual + F.linear(act(F.linear(x, gw, gb)) * F.linear(x, uw, ub), dw, db)
        self.length = end
        hidden = self._norm(torch, hidden, *self.final_norm)[:, -1:, :]  # transformers norms every row, then keeps the last
        return F.linear(hidden, self.head_weight, self.head_bias)[:, -1, :].to(torch.float32)

    def export(self) -> Any:
        """See :meth:`Stepper.export`."""
        from transformers import DynamicCache

        cache = DynamicCache()
        for index in range(len(self.layers)):
            cache.update(self.keys[index][:, :, : self.length].clone(), self.values[index][:, :, : self.length].clone(), index)
        return cache


STEPPERS: tuple[str, ...] = ("llama", "modules")
"""The kinds :func:`make_stepper` tries, in order; the first that supports the model runs it."""


def make_stepper(model: Any, kinds: tuple[str, ...] = STEPPERS) -> Stepper:
    """The first kind of ``kinds`` that supports ``model``.

    Raises:
        ValueError: An unknown kind, or none of them supports the model.
    """
    for kind in kinds:
        if kind not in Stepper.registry:
            raise ValueError(f"unknown stepper {kind!r}; choose from {', '.join(Stepper.registry)}")
        cls = Stepper.registry[kind]
        if cls.supports(model):
            return cls(model)
    raise ValueError(f"none of the steppers {', '.join(kinds)} runs this model")
