"""How the rtgrasp predictor turns model inputs into tokens: one phase of an answer at a time.

A :class:`Decoder` decodes from a prompt's inputs (the image and the text) or continues the cache
of an earlier phase, under an optional :class:`~rtgrasp_robot.predictors.rtgrasp.constrained.TokenConstraint`
and stopping at an optional marker. Two kinds, by ``predictor.decoder``:

* ``lean`` (greedy): one prefill through transformers (the image encoded once), then one forward
  pass a token through a :mod:`stepper <rtgrasp_robot.predictors.rtgrasp.steppers>` on the cache;
  a constraint's allowed ids come from its state (an automaton's, for the pose), and the stop
  marker is matched on the new token's text only. Its tokens are ``generate``'s.
* ``generate``: transformers' ``generate()`` with a logits processor and a stop-string criterion,
  the reference the lean loop is tested against, and the one that samples.

To constrain a phase, pass ``constraint=`` to :meth:`Decoder.decode`: an object with ``start()``,
``allowed(state)`` (a tensor of allowed ids or ``None``) and ``advance(state, token_id)``.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from rtgrasp_robot.predictors.rtgrasp.constrained import TokenConstraint, mask_scores, token_texts
from rtgrasp_robot.predictors.rtgrasp.steppers import Stepper, make_stepper

if TYPE_CHECKING:
    from rtgrasp_robot.llava.loading import LoadedVLM
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig


@dataclass
class Decoded:
    """One phase's output.

    Attributes:
        text: The new tokens' text, special tokens left out.
        sequence: Every token id, the prompt's and the new ones, (1, n) long.
        cache: What :meth:`Decoder.decode` continues from with ``resume=`` (the decoder's own).
        cached: Tokens of ``sequence`` that the cache holds (all but the last new one).
        epoch: Which prefill of the decoder's cache this phase continued (a lean decoder's
            cache is its own, so a phase can be resumed only until the next prefill).
    """

    text: str
    sequence: Any
    cache: Any
    cached: int
    epoch: int = 0


def shared_prefix(ids: Any, seen: Any) -> int:
    """How many leading tokens ``ids`` shares with ``seen`` (both 1-D), keeping at least one of
    ``ids`` to decode from."""
    n = min(len(ids) - 1, len(seen))
    differs = (ids[:n] != seen[:n]).nonzero()
    return int(differs[0, 0]) if len(differs) else n


class Decoder(abc.ABC):
    """Decodes the phases of an answer for one loaded model; built once per predictor.

    Args:
        vlm: The model and its processor.
        config: The predictor's settings (sampling, seed).
    """

    name: ClassVar[str]
    samples: ClassVar[bool] = False
    """Whether it can sample (``predictor.sample``); otherwise it decodes greedily."""
    registry: ClassVar[dict[str, type[Decoder]]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" in cls.__dict__:
            Decoder.registry[cls.name] = cls

    def __init__(self, vlm: LoadedVLM, config: RtGraspPredictorConfig) -> None:
        self.vlm = vlm
        self.config = config
        self.tokenizer = vlm.processor.tokenizer

    @abc.abstractmethod
    def decode(
        self,
        inputs: dict[str, Any],
        max_new_tokens: int,
        *,
        stop: str | None = None,
        constraint: TokenConstraint | None = None,
        resume: Decoded | None = None,
    ) -> Decoded:
        """Decode up to ``max_new_tokens`` after ``inputs``, or end-of-sequence.

        Args:
            inputs: The processor's tensors for the whole text so far (with the image).
            max_new_tokens: The budget.
            stop: Stop once the text reaches this marker (the token that completes it is kept).
            constraint: Only the tokens it allows.
            resume: An earlier phase whose cache holds a prefix of ``inputs``: only the rest is
                computed (the image is not encoded again).
        """


class GenerateDecoder(Decoder):
    """transformers' ``generate()``: the reference, and sampling."""

    name = "generate"
    samples = True

    def __init__(self, vlm: LoadedVLM, config: RtGraspPredictorConfig) -> None:
        super().__init__(vlm, config)
        self._stops: dict[str, Any] = {}

    def _stop_at(self, marker: str) -> Any:
        """The stopping criterion at ``marker``, built once (it scans the whole vocabulary)."""
        from transformers import StopStringCriteria

        if marker not in self._stops:
            self._stops[marker] = StopStringCriteria(self.tokenizer, [marker])
        return self._stops[marker]

    def decode(
        self,
        inputs: dict[str, Any],
        max_new_tokens: int,
        *,
        stop: str | None = None,
        constraint: TokenConstraint | None = None,
        resume: Decoded | None = None,
    ) -> Decoded:
        """See :meth:`Decoder.decode`."""
        import torch

        cfg = self.config
        if cfg.sample:
            torch.manual_seed(cfg.seed)
        sampling = {"do_sample": True, "temperature": cfg.temperature, "top_p": cfg.top_p} if cfg.sample else {"do_sample": False}
        kwargs: dict[str, Any] = {}
        if stop is not None:
            kwargs["stopping_criteria"] = [self._stop_at(stop)]
        if constraint is not None:
            kwargs["logits_processor"] = [constraint.logits_processor()]
        start = inputs["input_ids"].shape[1]
        if resume is not None:
            inputs = self._continue_from(inputs, resume)
        output = self.vlm.model.generate(
            **inputs,
            max_new_tokens=max_new_tokens,
            pad_token_id=self.tokenizer.pad_token_id,
            return_dict_in_generate=True,
            **sampling,
            **kwargs,
        )
        sequences = output.sequences
        text = self.tokenizer.decode(sequences[0, start:], skip_special_tokens=True)
        cache = output.past_key_values
        return Decoded(text, sequences, cache, cache.get_seq_length())

    @staticmethod
    def _continue_from(inputs: dict[str, Any], resume: Decoded) -> dict[str, Any]:
        """The inputs with the earlier phase's cache, cropped to the tokens both share."""
        cache = resume.cache
        shared = shared_prefix(inputs["input_ids"][0], resume.sequence[0, : resume.cached])
        if shared < cache.get_seq_length():
            cache.crop(shared - cache.get_seq_length())  # a negative count: drop that many from the end
        return {"input_ids": inputs["input_ids"], "attention_mask": inputs["attention_mask"], "cache": cache}


class StopMarker:
    """Whether the text reaches a marker with the token just decoded: transformers'
    ``StopStringCriteria`` rule (the marker overlaps the last token), on the new token's text.
    It starts from no text, where the criterion also sees the prompt's end: the same wherever the
    prompt cannot end in a part of the marker (a chat prompt ends in ``ASSISTANT:`` or a newline).

    Args:
        marker: The text to stop at.
        texts: Each token id's text (as it reads after other text).
    """

    def __init__(self, marker: str, texts: dict[int, str]) -> None:
        self.marker = marker
        self.texts = texts
        self.tail = ""

    def reset(self) -> None:
        """Forget the text so far."""
        self.tail = ""

    def hit(self, token_id: int) -> bool:
        """Add a token; whether the marker now ends in it. The text kept is shorter than the
        marker, so a match found in it and the new text overlaps the new token."""
        text = self.tail + self.texts.get(token_id, "")
        keep = len(self.marker) - 1
        self.tail = text[-keep:] if keep else ""
        return self.marker in text


class LeanDecoder(Decoder):
    """Greedy decoding in a loop of its own: one prefill, one stepper pass a token."""

    name = "lean"

    def __init__(self, vlm: LoadedVLM, config: RtGraspPredictorConfig) -> None:
        super().__init__(vlm, config)
        self.stepper: Stepper = make_stepper(vlm.model)
        eos = vlm.model.generation_config.eos_token_id  # what generate stops at: none where it names none
        self.eos_ids = {eos} if isinstance(eos, int) else set(eos or ())
        self._texts: dict[int, str] | None = None
        self._epoch = 0

    def _stop(self, marker: str) -> StopMarker:
        if self._texts is None:  # built once: it decodes the whole vocabulary
            self._texts = {i: text for text, ids in token_texts(self.tokenizer).items() for i in ids}
        return StopMarker(marker, self._texts)

    def _prefill(self, inputs: dict[str, Any], max_new_tokens: int) -> Any:
        out = self.vlm.model(**inputs, use_cache=True, logits_to_keep=1)
        length = inputs["input_ids"].shape[1]
        self.stepper.start(out.past_key_values, length, length + max_new_tokens)
        self._epoch += 1
        return out.logits[:, -1, :].float()

    def _resume(self, ids: Any, resume: Decoded) -> Any:
        shared = shared_prefix(ids[0], resume.sequence[0, : resume.cached])
        self.stepper.crop(shared)
        return self.stepper.forward(ids[:, shared:])

    def decode(
        self,
        inputs: dict[str, Any],
        max_new_tokens: int,
        *,
        stop: str | None = None,
        constraint: TokenConstraint | None = None,
        resume: Decoded | None = None,
    ) -> Decoded:
        """See :meth:`Decoder.decode`.

        Raises:
            ValueError: ``resume`` is not this decoder's last prefill (another decode started
                since: one predictor answers one conversation at a time).
        """
        import torch

        ids = inputs["input_ids"]
        with torch.inference_mode():
            if resume is not None:
                if resume.cache is not self.stepper or resume.epoch != self._epoch:
                    raise ValueError("a lean decoder resumes only its own last prefill")
                logits = self._resume(ids, resume)
            else:
                logits = self._prefill(inputs, max_new_tokens)
            new = self._loop(logits, max_new_tokens, self._stop(stop) if stop is not None else None, constraint)
        sequence = torch.cat([ids, torch.tensor([new], dtype=ids.dtype, device=ids.device)], dim=1)
        text = self.tokenizer.decode(new, skip_special_tokens=True)
        return Decoded(text, sequence, self.stepper, self.stepper.length, self._epoch)

    def _loop(self, logits: Any, max_new_tokens: int, stop: StopMarker | None, constraint: TokenConstraint | None) -> list[int]:
        """Greedy tokens from the first logits on: the argmax of what the constraint allows,
        until end-of-sequence, the stop marker or the budget; the last token is not run."""
        import torch

        state = constraint.start() if constraint is not None else None
        new: list[int] = []
        step = torch.empty((1, 1), dtype=torch.long, device=logits.device)
        while True:
            if constraint is not None:
                logits = mask_scores(logits, constraint.allowed(state))
            token = int(logits.argmax(-1))
            new.append(token)
            if token in self.eos_ids or len(new) >= max_new_tokens or (stop is not None and stop.hit(token)):
                return new
            if constraint is not None:
                state = constraint.advance(state, token)
            step[0, 0] = token
            logits = self.stepper.forward(step)


DECODERS: tuple[str, ...] = ("auto", *Decoder.registry)
"""``predictor.decoder`` values: ``auto`` is ``lean`` for greedy decoding, ``generate`` to sample."""


def decoder_kind(config: RtGraspPredictorConfig) -> type[Decoder]:
    """The decoder ``config.decoder`` names (``auto``: lean, or generate to sample); checked
    before a model is loaded.

    Raises:
        ConfigError: A decoder that cannot sample, with ``predictor.sample`` set.
    """
    from rtgrasp_robot.errors import ConfigError

    name = config.decoder
    if name == "auto":
        name = "generate" if config.sample else "lean"
    kind = Decoder.registry[name]
    if config.sample and not kind.samples:
        raise ConfigError(
            "<workcell>", "predictor.decoder", f"the {name} decoder is greedy: set predictor.decoder=generate (or auto) to sample"
        )
    return kind
