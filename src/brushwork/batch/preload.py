"""What the local pool's fork server loads once for every worker it forks
(:class:`brushwork.batch.executors.LocalPool`): the brushwork modules a task needs, numba
with its CPU target built (:func:`brushwork.jit.warm_up`), PyAV and OpenCV.  None of them
starts a thread, so forking after them is safe; each worker then starts a task with them
loaded instead of spending 0.5-0.8 s of its first task importing them."""

import av  # noqa: F401
import cv2  # noqa: F401

import brushwork.batch.work  # noqa: F401
import brushwork.registry  # noqa: F401
import brushwork.runner  # noqa: F401
import brushwork.video.driver  # noqa: F401
from brushwork.jit import warm_up

warm_up()
