<?xml version="1.0"?>
<!-- A test copy of the DESIGN §5 structure, for rendering tests before onboard/trees lands. -->
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <ReactiveFallback name="Root">
      <ReactiveSequence name="EndMission">
        <MissionOver/>
        <BackToStation/>
      </ReactiveSequence>
      <ForceRunning>
        <ReactiveFallback name="Mission">
          <ReactiveSequence name="Work">
            <IsBatteryEnough/>
            <ReactiveFallback>
              <ForceFailure>
                <SubTree ID="DropToolTree"/>
              </ForceFailure>
              <ReactiveSequence>
                <Inverter><Idle/></Inverter>
                <SubTree ID="PerformTaskTree"/>
              </ReactiveSequence>
            </ReactiveFallback>
          </ReactiveSequence>
          <ReactiveFallback name="Charge">
            <IsBatteryFull/>
            <SubTree ID="RechargeTree"/>
          </ReactiveFallback>
        </ReactiveFallback>
      </ForceRunning>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="DropToolTree">
    <ReactiveSequence><NeedToDropTool/><DropTool/></ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="PerformTaskTree">
    <ReactiveFallback>
      <ReactiveSequence><IsTaskInspect/><SubTree ID="InspectTree"/></ReactiveSequence>
      <ReactiveSequence><IsTaskMonitor/><Fallback><IsNearHuman/><GoNearHuman/></Fallback><MonitorHumanTarget/></ReactiveSequence>
      <ReactiveSequence><IsTaskRecharge/><SubTree ID="RechargeTree"/></ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="InspectTree">
    <ReactiveSequence><Fallback><IsNearWP/><GoNearWP/></Fallback><TakeImage/></ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="RechargeTree">
    <ReactiveSequence><Fallback><IsNearChargingPad/><GoNearChargingPad/></Fallback><Recharge/></ReactiveSequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="MissionOver"/><Action ID="BackToStation"/><Condition ID="IsBatteryEnough"/>
    <Condition ID="Idle"/><Condition ID="IsBatteryFull"/><Decorator ID="ForceRunning"/>
  </TreeNodesModel>
</root>
