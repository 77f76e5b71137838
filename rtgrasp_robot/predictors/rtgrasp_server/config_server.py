"""Config of the ``rtgrasp-server`` predictor."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from rtgrasp_robot.answer.variants import ANSWER_FORMATS
from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.net.urls import is_server_url
from rtgrasp_robot.predictors.predictor import PredictorConfig

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.predictors.rtgrasp_server.server_predictor import ServerPredictor


@PredictorConfig.register("rtgrasp-server")
@dataclass(frozen=True, kw_only=True)
class ServerPredictorConfig(PredictorConfig):
    """A chat-completions server (vLLM, SGLang, ...) serving LLaVA with the RT-Grasp adapter."""

    url: str = setting(
        "http://127.0.0.1:8000",
        help="server base URL; /v1/chat/completions is appended",
        pattern=is_server_url,
        pattern_help="use an http:// or https:// URL with a host and a port from 1 to 65535, e.g. http://127.0.0.1:8000",
    )
    model_name: str = setting("rtgrasp", help="the model name the server knows the model by")
    timeout_s: float = setting(30.0, help="time allowed for one request [s]", gt=0.0, le=600.0)
    retries: int = setting(2, help="further attempts after a timeout, a refused connection or a 5xx", ge=0, le=10)
    backoff_s: float = setting(0.5, help="wait before the first retry, doubled each time [s]", ge=0.0, le=30.0)
    max_tokens: int = setting(256, help="answer token budget", ge=16, le=4096)
    temperature: float = setting(0.0, help="sampling temperature (0: greedy)", ge=0.0, le=5.0)
    variant: str = setting(
        "rt",
        help="the answer variant the served model was trained on: how its answers are parsed and constrained",
        pattern=lambda v: v in ANSWER_FORMATS,
        pattern_help=f"one of {', '.join(ANSWER_FORMATS)}",
    )
    constraint: Literal["structured-outputs", "guided-regex", "regex", "none"] = setting(
        "structured-outputs",
        help="how the request asks the server to hold the answer to the variant's form: structured-outputs (vLLM 0.12 and later), "
        "guided-regex (older vLLM), regex (SGLang), none",
    )

    def make(self, context: BuildContext) -> ServerPredictor:
        """Build the client (no request is sent until the first prediction)."""
        from rtgrasp_robot.predictors.rtgrasp_server.server_predictor import ServerPredictor

        return ServerPredictor(self)
