# The fixture that starts the services (system_fixture.cpp), compiled once for the integration,
# reliability and hostile tests and the benchmarks (tests/bench's crane_scale_bench links it too).
# CRANE_IT_SOURCE_DIR / CRANE_IT_BINARY_DIR go to every user: the tests' files and logs are here.
add_library(crane_it_fixture STATIC system_fixture.cpp)
target_include_directories(crane_it_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crane_it_fixture PUBLIC crane_client GTest::gtest)
target_compile_definitions(crane_it_fixture PUBLIC
  CRANE_IT_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  CRANE_IT_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# Integration tests: the real service executables as child processes, real DDS over loopback.
add_executable(crane_integration_tests system_test.cpp stop_test.cpp bridge_test.cpp order_test.cpp)
target_link_libraries(crane_integration_tests PRIVATE crane_it_fixture crane_client GTest::gtest GTest::gtest_main)
# The tests start these executables.
add_dependencies(crane_integration_tests crane_dispatcher crane_planner crane_controller crane_simulator cranectl)

# One CTest test per case, each on its own DDS domain so that they can run in parallel
# (ports 7400 + 250·domain; domains 70–79 are the integration tests').
set(CRANE_IT_CASES
  CraneSystemTest.PaperExperimentSucceedsWithinTolerances
  CraneSystemTest.QueuedJobsStartWhereThePreviousOneEnded
  CraneSystemTest.InvalidJobsAreRejectedWithoutDisturbingTheRunningJob
  CraneSystemTest.CancelMidMoveStopsTheTrolley
  CraneSystemTest.EmergencyStopCancelsRunningAndQueuedJobs
  CraneSystemTest.LateMesReadsFinalStatus
  InfeasiblePlanTest.InfeasibleJobIsRejectedWithThePlannersReason
  ServiceStartup.BadConfigStopsWithFileLineKeyReason
  LoopbackDefault.ParticipantUsesOnlyLoopbackTransports)
# crane_add_dds_cases(PREFIX EXE FIRST_DOMAIN TIMEOUT LABELS CASE...): one CTest test per gtest
# case, PREFIX.CASE, on domains FIRST_DOMAIN, FIRST_DOMAIN + 1, ...
function(crane_add_dds_cases prefix exe domain timeout labels)
  foreach(case IN LISTS ARGN)
    add_test(NAME ${prefix}.${case} COMMAND ${exe} --gtest_filter=${case})
    set_tests_properties(${prefix}.${case} PROPERTIES
      ENVIRONMENT "CRANE_DOMAIN_ID=${domain};SKIP_DEFAULT_XML_FILE=1"
      TIMEOUT ${timeout}
      LABELS "${labels}")
    math(EXPR domain "${domain} + 1")
  endforeach()
endfunction()
crane_add_dds_cases(integration crane_integration_tests 70 90 "integration;dds" ${CRANE_IT_CASES})
# Stops (emergency stop during a cancel's ramp, the latch and its reset, a cancel in stage 1):
# domains 63–65.
crane_add_dds_cases(integration crane_integration_tests 63 90 "integration;dds"
  CraneSystemTest.EmergencyStopDuringCancelStopRampHaltsWithinOneSecond
  CraneSystemTest.EmergencyStopLatchesUntilReset
  CraneSystemTest.CancelInStageOneStopsSwingFree)
# Confirmed emergency stops (issue 18): twenty from cranectl during a cancel's ramp, a paused
# controller, a heartbeat alone: domains 53-55.
crane_add_dds_cases(integration crane_integration_tests 53 400 "integration;dds"
  CraneSystemTest.EmergencyStopFromCranectlDuringACancelsStopRampBrakesEveryTime
  CraneSystemTest.EmergencyStopOfAPausedControllerIsNotConfirmedAndLatchesOnResume
  CraneSystemTest.AHeartbeatListingTheCraneAloneBrakesAndLatchesIt)

# A crane with a bridge (lab-crane-3d-it.yaml): a diagonal job, targets beyond the runway, a cancel
# and an emergency stop during a diagonal move. Domains 56-59.
crane_add_dds_cases(integration crane_integration_tests 56 120 "integration;dds"
  BridgeSystemTest.DiagonalJobRunsThroughTheStackSwingFree
  BridgeSystemTest.BridgeTargetsBeyondTheRunwayAreRejectedWithTheReason
  BridgeSystemTest.CancelDuringADiagonalMoveStopsSwingFreeOnBothAxes
  BridgeSystemTest.EmergencyStopDuringADiagonalMoveBrakesBothAxes)

# Transport orders (lab-hall-it.yaml): an order round a tall region with its confirmations, a
# cancel and an emergency stop in every step, places the crane cannot serve. Domains 48, 60, 68-69.
crane_add_dds_cases(integration crane_integration_tests 60 240 "integration;dds"
  OrderSystemTest.OrderBetweenLocationsRunsAroundTheTallRegionWithConfirmations)
crane_add_dds_cases(integration crane_integration_tests 68 300 "integration;dds"
  OrderSystemTest.CancelInEveryStepEndsTheOrderAndHoldsTheLoad
  OrderSystemTest.EmergencyStopInEveryStepLatchesAndHoldsTheLoad)
crane_add_dds_cases(integration crane_integration_tests 48 120 "integration;dds"
  OrderSystemTest.OrdersNamingPlacesTheCraneCannotServeAreRejected)

# README command 1 end to end, on the built tree: four services, `cranectl submit --wait` of the
# paper's experiment, clean shutdown. Passes only when the job succeeds.
add_test(NAME integration.DemoJobThroughCranectl
  COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/demo-job.sh ${PROJECT_BINARY_DIR})
set_tests_properties(integration.DemoJobThroughCranectl PROPERTIES
  ENVIRONMENT "CRANE_DOMAIN_ID=79;SKIP_DEFAULT_XML_FILE=1;CRANE_JOB_STORE=${CMAKE_CURRENT_BINARY_DIR}/logs/demo.jobs.sqlite"
  TIMEOUT 120
  LABELS "integration;dds")

# Reliability (issue 4): lost links, killed components, dispatcher restart with its job store,
# graceful shutdown, several cranes, overload. Domains 80–99, one per test.
add_executable(crane_reliability_tests reliability_test.cpp)
target_link_libraries(crane_reliability_tests PRIVATE crane_it_fixture crane_client crane_store GTest::gtest
  GTest::gtest_main)
add_dependencies(crane_reliability_tests crane_dispatcher crane_planner crane_controller crane_simulator)
set(CRANE_RELIABILITY_CASES
  ReliabilityTest.SimulatorBrakesWhenActuatorCommandsStop
  ReliabilityTest.SimulatorKilledMidMoveFailsJobQueuedJobWaits
  DispatcherRestartTest.KilledDispatcherLosesNoJobAndNeverRerunsAMove
  DispatcherRestartTest.KilledDispatcherAndControllerWithALiveMesWriterNeverRerunAFinishedJob
  DispatcherRestartTest.CorruptStoreStopsTheDispatcherNamingTheFile
  ReliabilityTest.SigtermDuringMoveStopsTrolleyAndCleansUp
  ReliabilityTest.ThreeCranesRunConcurrentlyAndAFaultStaysOnItsCrane
  ReliabilityTest.BurstOf500JobsFromFiveSubmitters
  ReliabilityTest.PlannerKilledWhilePlanningFailsJobQueuedJobWaits
  ReliabilityTest.ControllerKilledDuringJobFailsJobQueuedJobWaits)
crane_add_dds_cases(reliability crane_reliability_tests 80 180 "integration;dds;reliability"
  ${CRANE_RELIABILITY_CASES})
# (domains 80-89 are full)
crane_add_dds_cases(reliability crane_reliability_tests 51 60 "integration;dds;reliability"
  DispatcherRestartTest.NoStoreIsAnExplicitChoiceThatTheDispatcherWarnsAbout
  ReliabilityTest.ThreeCranesHostedByOneProcessEachAndAStopStaysOnItsCrane)
# The load tests run alone: 500 submissions from five fresh participants, or three cranes' 1 kHz
# loops, next to another real-time test on a 2-core machine starve the controllers (a burst once
# failed its first job "controller_lost: silent for 0.5 s" that way).
set_tests_properties(
  reliability.ReliabilityTest.BurstOf500JobsFromFiveSubmitters
  reliability.ReliabilityTest.ThreeCranesRunConcurrentlyAndAFaultStaysOnItsCrane
  reliability.ReliabilityTest.ThreeCranesHostedByOneProcessEachAndAStopStaysOnItsCrane
  PROPERTIES RUN_SERIAL TRUE)

# Hostile samples on every topic a service reads, against the real services (the DDS-boundary
# validation), and the dispatcher crash loop. crane_hostile_peer writes raw CDR under the
# generated type names and must not link crane_idl (its bounded types cannot say what a hostile
# peer says). Domains 90–99, one per test.
add_executable(crane_hostile_peer hostile_peer.cpp)
target_link_libraries(crane_hostile_peer PRIVATE crane_dds_security fastrtps fastcdr)
target_compile_definitions(crane_hostile_peer PRIVATE
  CRANE_HOSTILE_DEFAULT_PROFILE="${PROJECT_SOURCE_DIR}/configs/loopback-profile.xml")
add_executable(crane_hostile_tests hostile_test.cpp)
target_link_libraries(crane_hostile_tests PRIVATE crane_it_fixture crane_client GTest::gtest GTest::gtest_main)
target_compile_definitions(crane_hostile_tests PRIVATE
  CRANE_HOSTILE_PEER="$<TARGET_FILE:crane_hostile_peer>")
add_dependencies(crane_hostile_tests crane_hostile_peer crane_dispatcher crane_planner crane_controller crane_simulator)
set(CRANE_HOSTILE_CASES
  HostileTest.JobRequestsAreRejectedOrDropped
  HostileTest.StopCommandsDoNotStopTheRunningJob
  HostileTest.PlanRequestsAreDroppedByThePlanner
  HostileTest.OversizedPlanDoesNotDisturbTheRunningJob
  HostileTest.StrangersPlanBeyondTheRailIsNotExecuted
  HostileTest.FakeSupervisorsPlanBeyondTheRailIsRefusedByTheController
  HostileTest.OutOfRangeActuatorCommandsDoNotMoveTheCrane
  HostileTest.NonFiniteTelemetryDoesNotDisturbTheMove
  HostileTest.GarbageStatusesDoNotDisturbTheMove
  HostileCrashLoopTest.RestartedDispatcherReadsTheHeldHostileRequestsAndStaysUp)
crane_add_dds_cases(hostile crane_hostile_tests 90 180 "integration;dds;reliability" ${CRANE_HOSTILE_CASES})
# A plan through a blocked region (lab-hall-it.yaml), refused by the controller's floor check: domain 49.
crane_add_dds_cases(hostile crane_hostile_tests 49 180 "integration;dds;reliability"
  HostileFloorTest.FakeSupervisorsPlanThroughABlockedRegionIsRefusedByTheController)
