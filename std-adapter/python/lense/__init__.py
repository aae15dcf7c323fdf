"""lense from Python: teach, recognise and correct objects seen as point clouds.

A *cloud* is one view of one object: a numpy array (or anything ``numpy.asarray`` takes) of
shape ``(N, 3)`` -- ``x, y, z`` in metres, sensor at the origin, as PCD files store views --
or ``(N, 6)`` -- ``x, y, z, r, g, b`` with colours 0 to 255. Clouds with a NaN or infinite
coordinate, no points, or another shape are refused with a ``ValueError``. Views denser than
the command line accepts are voxel-downsampled first, exactly as ``lense teach`` does.

- :class:`Agent`: the lense agent (teach, recognize, correct, save, load), the same memory
  files as the ``lense`` command.
- :func:`describe`: one representation of a cloud (``esf``, ``good``, ``vfh``, ``grsd``...).
- :func:`read_cloud`: a PCD or PLY file as an ``(N, 6)`` float32 array.
- :class:`Classifier`: a scikit-learn estimator over the agent (``fit``, ``predict``,
  ``partial_fit``, ``score``); its ``X`` is a sequence of clouds.
"""

import json
import os

import numpy as np

from . import _lense

__all__ = ["Agent", "Classifier", "describe", "read_cloud", "DEFAULT_MEMBERS"]

#: The members of an agent created without naming any: the handcrafted ensemble.
DEFAULT_MEMBERS = _lense.DEFAULT_MEMBERS


def _cloud(cloud):
    """The (bytes, columns) of one cloud, as the native module takes it."""
    try:
        array = np.asarray(cloud, dtype=np.float32)
    except (TypeError, ValueError) as e:
        raise ValueError(
            f"a cloud is an (N, 3) or (N, 6) array of numbers: {e}"
        ) from None
    if array.ndim != 2 or array.shape[1] not in (3, 6):
        raise ValueError(
            "a cloud is an (N, 3) array of x, y, z or an (N, 6) array of x, y, z, r, g, b; "
            f"got shape {array.shape}"
        )
    return np.ascontiguousarray(array, dtype="<f4").tobytes(), array.shape[1]


def _clouds(clouds):
    """A list of (bytes, columns): a sequence of clouds, or one cloud as a 2-d array."""
    if isinstance(clouds, np.ndarray) and clouds.ndim == 2:
        return [_cloud(clouds)]
    return [_cloud(c) for c in clouds]


def read_cloud(path):
    """The points of a PCD or PLY file: an ``(N, 6)`` float32 array ``x, y, z, r, g, b``
    (grey 128 when the file has no colour; points with a NaN coordinate dropped)."""
    data, n = _lense.read_cloud(os.fspath(path))
    return np.frombuffer(data, dtype="<f4").reshape(n, 6).copy()


def describe(cloud, representation="esf"):
    """The vector the agent's member ``representation`` stores for ``cloud``: a float32
    array (ESF 640 values, GOOD 243 at its default 9 bins, VFH 308, GRSD 21)."""
    data, cols = _cloud(cloud)
    return np.frombuffer(
        _lense.describe(data, cols, representation), dtype="<f4"
    ).copy()


class Agent:
    """The lense agent: an ensemble of k-NN learners over clouds.

    ``representations`` lists the members, ``+``-separated, each
    ``representation[:distance[:k[:unknown[:quantization]]]]``; what a member does not
    write comes from ``k``, ``distance``, ``unknown`` (``"auto"``: calibrated from what was
    taught, so a view far from everything is unknown; ``"off"``; or a distance) and
    ``quantize`` (how its memory stores instances: ``"off"``, ``"u16"`` or ``"u8"``, a
    quarter of the size). ``fusion`` combines the members' answers: ``"vote"``,
    ``"accuracy"`` or ``"distance"``.
    """

    def __init__(
        self,
        representations=DEFAULT_MEMBERS,
        k=3,
        distance="motyka",
        unknown="auto",
        fusion="vote",
        quantize="off",
    ):
        self._agent = _lense.Agent(
            representations,
            int(k),
            str(distance),
            str(unknown),
            str(fusion),
            str(quantize),
        )

    @classmethod
    def load(cls, path):
        """The agent saved in the memory file ``path`` (by :meth:`save` or ``lense teach``)."""
        agent = cls.__new__(cls)
        agent._agent = _lense.Agent.load(os.fspath(path))
        return agent

    def to_bytes(self):
        """The contents of the memory file :meth:`save` would write."""
        return self._agent.to_bytes()

    @classmethod
    def from_bytes(cls, data):
        """The agent held in ``data``, the contents of a memory file."""
        agent = cls.__new__(cls)
        agent._agent = _lense.Agent.from_bytes(bytes(data))
        return agent

    # Pickling (joblib's n_jobs, copy.deepcopy) goes through the memory file's bytes.
    def __getstate__(self):
        return {"memory": self.to_bytes()}

    def __setstate__(self, state):
        self._agent = _lense.Agent.from_bytes(state["memory"])

    def save(self, path):
        """Saves the agent into the memory file ``path`` (atomically)."""
        self._agent.save(os.fspath(path))

    def teach(self, label, clouds):
        """Teaches ``clouds`` (a sequence of clouds, or one cloud) as the category ``label``.
        All or nothing: when one view fails, nothing is stored."""
        self._agent.teach(str(label), _clouds(clouds))

    def recognize(self, cloud):
        """The agent's answer for ``cloud``, a dict: ``label`` (``None`` for unknown),
        ``votes``, ``distance``, ``nearest`` (the category the evidence points to, also when
        unknown), ``novelty`` (above 1 is unknown; ``None`` without thresholds),
        ``members`` (each member's answer, a dict of the same fields plus ``member``) and
        ``new_category``: the shape of ``lense recognize --json``."""
        return json.loads(self._agent.recognize(*_cloud(cloud)))

    recognise = recognize

    def correct(self, label, cloud):
        """Stores ``cloud`` under its true category ``label`` (after a wrong answer)."""
        self._agent.correct(str(label), *_cloud(cloud))

    def categories(self):
        """The category names, in the order they were taught."""
        return self._agent.categories()

    def members(self):
        """Each member's representation with all its parameters (``good(bins=9)``...),
        as the memory file records it."""
        return self._agent.members()

    def __repr__(self):
        return f"lense.Agent(members={self.members()!r}, categories={self.categories()!r})"


try:
    from sklearn.base import BaseEstimator, ClassifierMixin
except ImportError:  # scikit-learn is optional: only the Classifier needs it
    BaseEstimator = ClassifierMixin = None

if BaseEstimator is not None:

    class Classifier(ClassifierMixin, BaseEstimator):
        """A scikit-learn classifier over the lense :class:`Agent`.

        ``X`` is a sequence of clouds (a list of ``(N, 3)`` or ``(N, 6)`` arrays, ``N``
        may differ per view), ``y`` their labels (any values; names in the agent are
        ``str(label)``). ``fit`` starts a new agent, ``partial_fit`` teaches more to the
        one it has (lifelong learning: nothing is retrained), ``predict`` recognises,
        ``score`` is the accuracy. With ``unknown="off"`` (the default here) every view
        gets a known label; with ``"auto"`` or a distance, ``predict`` answers
        ``unknown_label`` for a view of no known category.
        """

        def __init__(
            self,
            representations=DEFAULT_MEMBERS,
            k=3,
            distance="motyka",
            unknown="off",
            fusion="vote",
            unknown_label=None,
        ):
            self.representations = representations
            self.k = k
            self.distance = distance
            self.unknown = unknown
            self.fusion = fusion
            self.unknown_label = unknown_label

        def _teach(self, X, y):
            X = list(X)
            y = list(y)
            if len(X) != len(y):
                raise ValueError(f"{len(X)} clouds but {len(y)} labels")
            groups = {}
            for cloud, label in zip(X, y):
                name = str(label)
                known = self.labels_.setdefault(name, label)
                if known != label:
                    raise ValueError(
                        f"the labels {known!r} and {label!r} have the same name {name!r}"
                    )
                groups.setdefault(name, []).append(cloud)
            for name, clouds in groups.items():
                self.agent_.teach(name, clouds)
            try:
                classes = sorted(self.labels_.values())
            except TypeError:  # labels of mixed types
                classes = sorted(self.labels_.values(), key=str)
            self.classes_ = np.array(classes)

        def fit(self, X, y):
            """Teaches a new agent the clouds ``X`` with labels ``y``."""
            self.agent_ = Agent(
                self.representations, self.k, self.distance, self.unknown, self.fusion
            )
            self.labels_ = {}
            self._teach(X, y)
            return self

        def partial_fit(self, X, y, classes=None):
            """Teaches the clouds ``X`` with labels ``y`` to the agent it has (a new one on
            the first call); ``classes`` is accepted for scikit-learn's interface and not
            needed, since a new label is a new category."""
            if not hasattr(self, "agent_"):
                return self.fit(X, y)
            self._teach(X, y)
            return self

        def recognize(self, cloud):
            """The agent's full answer for one cloud (see :meth:`Agent.recognize`)."""
            from sklearn.utils.validation import check_is_fitted

            check_is_fitted(self, "agent_")
            return self.agent_.recognize(cloud)

        def predict(self, X):
            """The label of each cloud of ``X`` (``unknown_label`` for unknown)."""
            answers = [self.recognize(cloud)["label"] for cloud in X]
            labels = [
                self.unknown_label if a is None else self.labels_[a] for a in answers
            ]
            if any(a is None for a in answers):
                return np.array(labels, dtype=object)
            return np.array(labels)

else:

    class Classifier:
        """Needs scikit-learn (``pip install scikit-learn``)."""

        def __init__(self, *args, **kwargs):
            raise ImportError("lense.Classifier needs scikit-learn: pip install scikit-learn")
