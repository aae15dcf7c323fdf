"""scikit-learn's QDA on lense's descriptors, for REPRODUCTION.md ("QDA's ridge").

The paper's Table 1 ran scikit-learn classifiers at their defaults; QDA's default
reg_param = 0 leaves the class covariances singular when a category has fewer training
views than the descriptor has dimensions. This script measures that on the same features
lense evaluates: 10 stratified folds, average class accuracy per reg_param.

Input: lines "<descriptor> <path> <values...>", the path's first folder being the category
(made with `lense describe`, see REPRODUCTION.md). Needs scikit-learn < 1.6 (newer versions
refuse to fit a rank-deficient class) and numpy.
"""
import sys
import time
import warnings

import numpy as np
from sklearn.discriminant_analysis import QuadraticDiscriminantAnalysis
from sklearn.metrics import balanced_accuracy_score
from sklearn.model_selection import StratifiedKFold


def main(path):
    rows = {}
    with open(path) as f:
        for line in f:
            descriptor, view, *values = line.split()
            category = view.lstrip("./").split("/")[0]
            rows.setdefault(descriptor, []).append((category, np.array(values, float)))
    for descriptor, views in rows.items():
        y = np.array([c for c, _ in views])
        x = np.stack([v for _, v in views])
        for reg in [0.0, 1e-6, 1e-3, 1e-2, 1e-1]:
            predicted = np.empty(len(y), dtype=y.dtype)
            start = time.time()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                folds = StratifiedKFold(10, shuffle=True, random_state=0)
                for train, test in folds.split(x, y):
                    model = QuadraticDiscriminantAnalysis(reg_param=reg).fit(x[train], y[train])
                    predicted[test] = model.predict(x[test])
            messages = sorted({str(w.message)[:40] for w in caught})
            print(
                f"{descriptor} d={x.shape[1]} reg_param={reg:g} "
                f"ACA={balanced_accuracy_score(y, predicted):.4f} "
                f"{time.time() - start:.1f}s warnings={len(caught)} {messages}"
            )


if __name__ == "__main__":
    main(sys.argv[1])
