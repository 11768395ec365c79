"""webviz: a browser lab for robot-arm trajectories, and the planning back end behind it."""

from . import replay as replay
from . import robots as robots
from .arm import Arm as Arm
from .arm import load_arm as load_arm
from .check import Report as Report
from .check import check as check
from .errors import InfeasibleError as InfeasibleError
from .errors import InvalidInputError as InvalidInputError
from .errors import LimitError as LimitError
from .errors import NotConvergedError as NotConvergedError
from .errors import SingularityError as SingularityError
from .errors import UnreachableError as UnreachableError
from .errors import WebvizError as WebvizError
from .files import read_csv as read_csv
from .files import read_npz as read_npz
from .files import read_ros_yaml as read_ros_yaml
from .files import read_waypoints as read_waypoints
from .files import write_csv as write_csv
from .files import write_npz as write_npz
from .files import write_ros_yaml as write_ros_yaml
from .files import write_trajectory as write_trajectory
from .kinematics import BRANCHES as BRANCHES
from .kinematics import IKResult as IKResult
from .kinematics import ToolTarget as ToolTarget
from .kinematics import fk as fk
from .kinematics import ik as ik
from .kinematics import ik_numeric as ik_numeric
from .kinematics import jacobian as jacobian
from .kinematics import resolved_rate as resolved_rate
from .kinematics import tool_pose as tool_pose
from .kinematics import tool_target as tool_target
from .laws import METHODS as METHODS
from .limits import Limits as Limits
from .metrics import Metrics as Metrics
from .metrics import Quality as Quality
from .metrics import metrics as metrics
from .metrics import quality as quality
from .planning import plan as plan
from .trajectory import Trajectory as Trajectory
from .verdict import Verdict as Verdict
from .verdict import Violation as Violation

__version__ = "0.1.0"
